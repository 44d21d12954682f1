# The merge of the study's shards, after every index of job/sheen-study has ended:
#   kubectl apply -f merge-job.yaml && kubectl logs -f job/sheen-study-merge
# It writes study.csv, study.json and the diagram into /work/study, or fails naming every
# point whose shard did not finish; then rerun the study Job (finished shards skip their
# work) and this one.
apiVersion: batch/v1
kind: Job
metadata:
  name: sheen-study-merge
  labels:
    app.kubernetes.io/name: sheen
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sheen
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/sheen:latest
          args: ["study", "merge", "/work/study"]
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: sheen-work
