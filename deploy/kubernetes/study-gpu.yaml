# A sheen study as a Kubernetes Indexed Job on GPU nodes: one pod per shard, each running
# `sheen study ... --shard auto` (the shard is JOB_COMPLETION_INDEX of SHEEN_SHARD_COUNT).
# Every pod writes into one ReadWriteMany volume; merge-job.yaml joins the shards.
#
#   kubectl apply -f study-gpu.yaml
#   kubectl wait --for=condition=complete --timeout=2h job/sheen-study
#   kubectl apply -f merge-job.yaml
#
# NVIDIA nodes: the device plugin hands the pod a GPU, and the NVIDIA container toolkit
# mounts the driver's Vulkan ICD (nvidia_icd.json) and its libraries into the container
# only when NVIDIA_DRIVER_CAPABILITIES includes `graphics`; the image brings the Vulkan
# loader (libvulkan1). See docs/cluster.md.
apiVersion: batch/v1
kind: Job
metadata:
  name: sheen-study
  labels:
    app.kubernetes.io/name: sheen
spec:
  completionMode: Indexed
  completions: 8            # the number of shards, N
  parallelism: 4            # pods at once: the GPUs you may hold
  backoffLimitPerIndex: 2   # retries of each shard; a retry skips what the shard finished
  maxFailedIndexes: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sheen
    spec:
      restartPolicy: Never  # required by backoffLimitPerIndex: a retry is a new pod
      containers:
        - name: sheen
          image: registry.example.com/sheen:latest   # built from deploy/kubernetes/Dockerfile
          args: ["study", "/work/study.toml", "--out", "/work/study", "--shard", "auto"]
          env:
            - name: SHEEN_SHARD_COUNT
              value: "8"    # must equal spec.completions
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: "graphics,compute,utility"
          resources:
            limits:
              nvidia.com/gpu: 1
              memory: 4Gi
            requests:
              cpu: "1"
              memory: 2Gi
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: sheen-work   # ReadWriteMany, holding study.toml
