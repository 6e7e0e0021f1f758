# The merge after deploy/k8s/sweep-job.yaml is complete: every shard into
# /runs/t5/merged (variants.csv, study.json, summary.json), the same bytes as one
# machine. merge refuses (exit 2, naming it) a missing, duplicated or changed shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: dicycle-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: dicycle:latest
          command: ["/bin/sh", "-c"]
          args: ["exec dicycle merge /runs/t5/shard-*/ --out /runs/t5/merged"]
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: dicycle-runs
