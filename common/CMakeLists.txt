# common/: the library every process links. Each sub-library is its own target:
#   toro_core   time, config, logging helpers (no DDS)
#   toro_dds    Fast DDS plumbing (participant, typed endpoints, QoS profiles, deadline accounting)
#   toro_model  robot model: URDF via urdfdom, rigid-body dynamics on Eigen
#   toro_qp     dense active-set QP solver (Goldfarb-Idnani)
toro_add_subdirs()
