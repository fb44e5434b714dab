# The trustfly system as one pod: the five services of one mission (sparse forest, trust-aware
# planner, synthetic pilot 1, lockstep), for `podman kube play` (no daemon, no registry):
#   orchestration/containers/build_images.sh build            # localhost/trustfly:latest
#   mkdir -p /var/tmp/trustfly-out
#   CONTAINERS_CONF=orchestration/containers/containers.conf \
#     podman kube play --network none orchestration/containers/trustfly-pod.yaml
#   podman wait trustfly-sim                 # exit code 0: mission finished, report in /var/tmp/trustfly-out
#   CONTAINERS_CONF=... podman kube down orchestration/containers/trustfly-pod.yaml
# The containers of a pod share its network and IPC namespaces: with `--network none` the pod
# has only its own loopback, DDS runs on it (ROS_LOCALHOST_ONLY=1) and the services share
# /dev/shm, so the 2 MiB ESDF and the point clouds still travel zero-copy (data sharing).
# All start at once; the sim waits until every service has matched before it flies
# (--wait-subscribers), so no start order is needed. Change the mission in the sim's command.
apiVersion: v1
kind: Pod
metadata:
  name: trustfly
  labels:
    app: trustfly
spec:
  restartPolicy: Never
  volumes:
    - name: out
      hostPath:
        path: /var/tmp/trustfly-out
        type: DirectoryOrCreate
  containers:
    - name: perception
      image: localhost/trustfly:latest
      imagePullPolicy: Never
      command: [trustfly-perception, --root, /opt/trustfly, --lockstep, --octomap, /out/map.bt]
      env: &dds_env
        - {name: ROS_LOCALHOST_ONLY, value: "1"}
        - {name: ROS_DOMAIN_ID, value: "0"}
        - {name: TRUSTFLY_QOS_PROFILES, value: /opt/trustfly/orchestration/qos/profiles.xml}
      volumeMounts: &out_mount
        - {name: out, mountPath: /out}
    - name: trust
      image: localhost/trustfly:latest
      imagePullPolicy: Never
      command: [trustfly-trust, --root, /opt/trustfly, --lockstep]
      env: *dds_env
    - name: planner
      image: localhost/trustfly:latest
      imagePullPolicy: Never
      command: [trustfly-planner, --root, /opt/trustfly,
                --config, /opt/trustfly/services/planner/config/planner.yaml,
                --method, trust-aware, --lockstep]
      env: *dds_env
    - name: operator
      image: localhost/trustfly:latest
      imagePullPolicy: Never
      command: [trustfly-operator, --root, /opt/trustfly,
                --config, /opt/trustfly/services/operator/config/operator.yaml,
                --pilot, "synthetic:1", --seed, "1", --lockstep]
      env: *dds_env
    - name: sim
      image: localhost/trustfly:latest
      imagePullPolicy: Never
      command: [trustfly-sim, --root, /opt/trustfly, --forest, sparse, --seed, "1",
                --speed, lockstep, --method, trust-aware, --pilot, "1", --timeout-s, "150",
                --wait-subscribers, "3", --out, /out]
      env: *dds_env
      volumeMounts: *out_mount
