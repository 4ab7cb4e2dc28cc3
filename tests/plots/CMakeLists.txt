# Plot and report tests (plots/plot_run.py, plots/report.py; docs/report.md, "Tests"). They run
# bftsmpc-sim for their input and Debian's matplotlib (/usr/bin/python3); the report test also
# starts Debian's chromium itself and fails with the reason when it cannot.

set(PLOTS_PYTHON /usr/bin/python3)
set(PLOTS_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

# (a) every plot readable for every shipped scenario (incl. scenarios/safety/ if present).
file(GLOB PLOT_SCENARIOS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scenarios/*.yaml ${CMAKE_SOURCE_DIR}/scenarios/safety/*.yaml)
# *.vary.yaml are a campaign's scenario families (docs/campaign.md), not scenarios.
list(FILTER PLOT_SCENARIOS EXCLUDE REGEX "\\.vary\\.yaml$")
foreach(file ${PLOT_SCENARIOS})
  # A scenario with several EVs (`other_egos`) has its own simpler recording, which plot_run.py
  # does not draw yet (docs/scenarios.md "Several ego vehicles"): not a plot test.
  file(STRINGS ${file} _other_egos REGEX "^other_egos:")
  if(_other_egos)
    continue()
  endif()
  get_filename_component(name ${file} NAME_WE)
  get_filename_component(dir ${file} DIRECTORY)
  get_filename_component(group ${dir} NAME)
  if(group STREQUAL "safety")
    set(name safety_${name})
  endif()
  add_test(NAME plots.readable.${name}
           COMMAND ${PLOTS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_layout.py
                   --sim $<TARGET_FILE:bftsmpc-sim> --scenario ${file} --work ${PLOTS_WORK}/readable_${name})
  set_tests_properties(plots.readable.${name} PROPERTIES TIMEOUT 400)
endforeach()
add_test(NAME plots.readable.criterion_rejects_strip_layout
         COMMAND ${PLOTS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_layout.py --negative-control
                 --sim $<TARGET_FILE:bftsmpc-sim> --scenario ${CMAKE_SOURCE_DIR}/scenarios/highway_sensors.yaml
                 --work ${PLOTS_WORK}/negative_control)
set_tests_properties(plots.readable.criterion_rejects_strip_layout PROPERTIES TIMEOUT 120)

# report.py's input handling (no simulation, no browser).
add_test(NAME plots.report.input COMMAND ${PLOTS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_input.py)
set_tests_properties(plots.report.input PROPERTIES TIMEOUT 120)

# (b) report.html in headless Chromium.
add_test(NAME plots.report.renders_in_chromium
         COMMAND ${PLOTS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_chromium.py
                 --sim $<TARGET_FILE:bftsmpc-sim> --work ${PLOTS_WORK}/report_chromium)
set_tests_properties(plots.report.renders_in_chromium PROPERTIES TIMEOUT 600)

# No bytecode caches in the source tree (plots/, tests/plots/) from these runs.
get_property(plot_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${plot_tests} PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
