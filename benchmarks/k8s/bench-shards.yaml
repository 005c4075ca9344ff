# fogbench's bench shards as a Kubernetes Indexed Job (docs/benchmark.md, "Sharding a run over
# a cluster"): the same 16 shards as benchmarks/slurm/run-arrays.sh, each pod running
# `fogbench bench CONFIG --cache /shared/fogbench-cache --shard I/16` with I = its completion
# index + 1, into one cache on a ReadWriteMany volume. A pod that fails or is evicted is run
# again (backoffLimitPerIndex); shards write whole cache entries only, so a rerun is harmless.
# Then the merge, the second Job below, created suspended and released once the shards'
# Job has succeeded:
#   kubectl apply -f benchmarks/k8s/bench-shards.yaml
#   kubectl wait --for=condition=complete job/fogbench-bench-shards --timeout=24h
#   kubectl patch job fogbench-bench-merge -p '{"spec":{"suspend":false}}'
# Not tested here (no cluster in CI); the image is any with fogbench on PATH and the checkout
# (configs, datasets) under /work.
apiVersion: batch/v1
kind: Job
metadata:
  name: fogbench-bench-shards
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: fogbench:latest
          workingDir: /work
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec fogbench --threads 8 bench benchmarks/table3-kitti2012.toml
              --cache /shared/fogbench-cache
              --shard $((JOB_COMPLETION_INDEX + 1))/16
          resources:
            requests:
              cpu: "8"
              memory: 8Gi
          volumeMounts:
            - name: shared
              mountPath: /shared
      # SIGTERM first (fogbench finishes the entry it is writing), SIGKILL after this.
      terminationGracePeriodSeconds: 30
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: fogbench-shared   # ReadWriteMany (NFS, CephFS, …)
---
# The merge: scores every prediction found in the cache and writes the results. Apply once
# the shards' Job is complete (above).
apiVersion: batch/v1
kind: Job
metadata:
  name: fogbench-bench-merge
spec:
  suspend: true   # released by the kubectl patch above
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: fogbench:latest
          workingDir: /work
          command:
            - fogbench
            - --threads
            - "8"
            - bench
            - benchmarks/table3-kitti2012.toml
            - --cache
            - /shared/fogbench-cache
            - --out
            - /shared/results/table3
          resources:
            requests:
              cpu: "8"
              memory: 8Gi
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: fogbench-shared
