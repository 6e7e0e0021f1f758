# A dicycle sweep as a Kubernetes Indexed Job (docs/studies.md, "On a cluster").
# Each of the 4 pods runs slice JOB_COMPLETION_INDEX of DICYCLE_SHARD_COUNT into
# /runs/t5/shard-I on a shared volume; a pod that is restarted resumes its shard.
# When the Job is complete, deploy/k8s/merge-job.yaml merges the shards:
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=2h job/dicycle-sweep
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# The image needs the dicycle binary on its PATH (cargo install --path . in a Rust
# image, then copy ~/.cargo/bin/dicycle into a slim one) and the study file; here both
# come from the image, the runs go to the PersistentVolumeClaim "dicycle-runs"
# (ReadWriteMany, so that every pod and the merge see it).
apiVersion: batch/v1
kind: Job
metadata:
  name: dicycle-sweep
spec:
  completionMode: Indexed
  completions: 4            # N: keep DICYCLE_SHARD_COUNT below equal to it
  parallelism: 4
  backoffLimitPerIndex: 2   # a failed slice is retried on its own (Kubernetes ≥ 1.29)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: dicycle:latest
          env:
            - name: DICYCLE_SHARD_COUNT
              value: "4"
            - name: RAYON_NUM_THREADS   # one thread per CPU of the pod's limit
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec dicycle sweep /studies/table5-iteration2.toml --shard-from-env
              --out /runs/t5/shard-$JOB_COMPLETION_INDEX --resume
          resources:
            requests: { cpu: "1", memory: 512Mi }
            limits: { cpu: "1", memory: 1Gi }
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: dicycle-runs
