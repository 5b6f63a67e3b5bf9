gimballab_core_module(protocols
  SOURCES protocols/protocol.cpp protocols/protocol_simulator.cpp
  DEPS math gimbal)
