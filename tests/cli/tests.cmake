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
