gimballab_add_gtest(test_math
  SOURCES core/math/test_rotation.cpp core/math/test_moving_mean.cpp core/math/test_stillness.cpp
  LINK gimballab_core_math)
