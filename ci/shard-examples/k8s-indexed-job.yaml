# Kubernetes Indexed Job: 6 pods, each gets JOB_COMPLETION_INDEX (0..5) and runs one shard;
# --shard-count must equal `completions`. The shards write to a shared volume; merge afterwards
# with `stewart-run merge /runs/shard-* --out /runs/merged` (e.g. a second Job).
apiVersion: batch/v1
kind: Job
metadata:
  name: stewart-sweep
spec:
  completionMode: Indexed
  completions: 6
  parallelism: 6
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: ghcr.io/stewart-hil/stewart-run:latest   # an image with stewart-run and scenarios/
          workingDir: /work
          command: ["/bin/sh", "-c"]
          args:
            - >-
              stewart-run --shard auto --shard-count 6 --no-record --quiet
              --out /runs/shard-$JOB_COMPLETION_INDEX 'scenarios/*.yaml' 'scenarios/sweeps/*.yaml'
              || [ $? -eq 1 ]
          resources:
            requests: {cpu: "2", memory: 256Mi}
          volumeMounts:
            - {name: runs, mountPath: /runs}
      volumes:
        - name: runs
          persistentVolumeClaim: {claimName: stewart-runs}
