gimballab_add_gtest(test_math SOURCES core/math/test_rotation.cpp LINK gimballab_core_math)
