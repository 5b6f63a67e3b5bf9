gimballab_add_gtest(test_gimbal SOURCES core/gimbal/test_gimbal_model.cpp core/gimbal/test_imu_simulator.cpp
  LINK gimballab_core_gimbal)
gimballab_add_gtest(test_gimbal_identification SOURCES core/gimbal/test_gimbal_identification.cpp
  LINK gimballab_core_evaluation)
