gimballab_core_module(math SOURCES math/rotation.cpp)
