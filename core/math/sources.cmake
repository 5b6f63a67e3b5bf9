gimballab_core_module(math SOURCES math/rotation.cpp math/moving_mean.cpp math/stillness.cpp)
