gimballab_add_gtest(test_protocols SOURCES core/protocols/test_protocols.cpp LINK gimballab_core_protocols)
gimballab_add_gtest(test_session_engine SOURCES core/protocols/test_session_engine.cpp LINK gimballab_core_protocols gimballab_core_session)

gimballab_add_gtest(test_step_log_alignment SOURCES core/protocols/test_step_log_alignment.cpp
                    LINK gimballab_core_protocols gimballab_core_calibration)
gimballab_add_gtest(test_resource_paths SOURCES core/protocols/test_resource_paths.cpp LINK gimballab_core_protocols)
