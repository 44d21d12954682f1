# The same sheen study on CPU nodes, with Mesa's lavapipe as the Vulkan device: no GPU is
# requested, VK_DRIVER_FILES names lavapipe's ICD (so no other driver is tried), and
# LP_NUM_THREADS gives lavapipe as many rasterizer threads as the pod has CPUs.
#
#   kubectl apply -f study-lavapipe.yaml
#   kubectl wait --for=condition=complete --timeout=2h job/sheen-study
#   kubectl apply -f merge-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: sheen-study
  labels:
    app.kubernetes.io/name: sheen
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  maxFailedIndexes: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sheen
    spec:
      restartPolicy: Never
      containers:
        - name: sheen
          image: registry.example.com/sheen:latest
          args: ["study", "/work/study.toml", "--out", "/work/study", "--shard", "auto"]
          env:
            - name: SHEEN_SHARD_COUNT
              value: "8"    # must equal spec.completions
            - name: VK_DRIVER_FILES
              value: /usr/share/vulkan/icd.d/lvp_icd.x86_64.json
            - name: LP_NUM_THREADS
              value: "2"    # = the CPU limit below
            - name: NODEVICE_SELECT
              value: "1"
          resources:
            limits:
              cpu: "2"
              memory: 4Gi
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: sheen-work
