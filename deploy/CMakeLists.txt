# deploy/: launcher, topic tool, QoS profiles, systemd units, run scripts.
toro_add_subdirs()
