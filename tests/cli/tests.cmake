# End-to-end tests of the gimballab-cli contract: real process runs, exit codes, JSON keys and
# CSV columns, on real recordings and simulated sessions.
gimballab_add_gtest(test_cli_contract SOURCES cli/test_cli_contract.cpp LINK gimballab_core)
add_dependencies(test_cli_contract gimballab-cli)
set_property(TEST test_cli_contract APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_property(TEST test_cli_contract APPEND PROPERTY ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
set_tests_properties(test_cli_contract PROPERTIES LABELS cli TIMEOUT 600)

gimballab_add_gtest(test_cli_nonfinite SOURCES cli/test_cli_nonfinite.cpp LINK gimballab_core_base)
add_dependencies(test_cli_nonfinite gimballab-cli)
set_property(TEST test_cli_nonfinite APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_nonfinite PROPERTIES LABELS cli)

# `filters` (the registry with units and ranges) and `tune` (grid search; its BROAD curve
# against `broad` on the shipped BROAD trials).
gimballab_add_gtest(test_cli_filters SOURCES cli/test_cli_filters.cpp LINK gimballab_core)
add_dependencies(test_cli_filters gimballab-cli)
set_property(TEST test_cli_filters APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_filters PROPERTIES LABELS cli)


# `session run` / `session resume`: whole guided sessions without a window, a kill and resume,
# a UDP device on 127.0.0.1.
gimballab_add_gtest(test_cli_session SOURCES cli/test_cli_session.cpp LINK gimballab_core_protocols)
add_dependencies(test_cli_session gimballab-cli)
set_property(TEST test_cli_session APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_session PROPERTIES LABELS cli TIMEOUT 300)

# Faults of a live UDP session: 20 SIGKILLs each resumed, the disk full (a file-size limit), a
# read-only session folder.
gimballab_add_gtest(test_cli_faults SOURCES cli/test_cli_faults.cpp LINK gimballab_core_session SQLite::SQLite3)
add_dependencies(test_cli_faults gimballab-cli)
set_property(TEST test_cli_faults APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_faults PROPERTIES LABELS cli TIMEOUT 300)

# The device vanishing and coming back during a live session: a UDP sender silent for 3 s
# (restarted, or its clock running on), a serial port (pseudo-terminal) closed and back at its path.
gimballab_add_gtest(test_cli_device_loss SOURCES cli/test_cli_device_loss.cpp LINK gimballab_core_protocols gimballab_core_session SQLite::SQLite3)
add_dependencies(test_cli_device_loss gimballab-cli)
set_property(TEST test_cli_device_loss APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_device_loss PROPERTIES LABELS cli TIMEOUT 300)

# `noise`, `simulate --protocol static-hold --hold-s` and `evaluate --ci`.
gimballab_add_gtest(test_cli_noise_ci SOURCES cli/test_cli_noise_ci.cpp LINK gimballab_core_base)
add_dependencies(test_cli_noise_ci gimballab-cli)
set_property(TEST test_cli_noise_ci APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_noise_ci PROPERTIES LABELS cli)

# `gimbal-cal` on a simulated gimbal-identify session and `evaluate --gimbal` with its model.
gimballab_add_gtest(test_cli_gimbal_cal SOURCES cli/test_cli_gimbal_cal.cpp LINK gimballab_core_base)
add_dependencies(test_cli_gimbal_cal gimballab-cli)
set_property(TEST test_cli_gimbal_cal APPEND PROPERTY ENVIRONMENT "GIMBALLAB_CLI=$<TARGET_FILE:gimballab-cli>")
set_tests_properties(test_cli_gimbal_cal PROPERTIES LABELS cli)
