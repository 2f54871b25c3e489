# Evaluation metrics (pure computation, synthetic trajectories) and the peers' published
# numbers on real data (evo, kitti-odom-eval), read through agrivo::io's trajectory readers.
agrivo_add_test(test_eval
  SOURCES test_statistics.cpp test_association.cpp test_alignment.cpp test_metrics.cpp
          test_kitti_metric.cpp test_peer_numbers.cpp test_trajectory_io.cpp
  DEPS agrivo::eval agrivo::io)
