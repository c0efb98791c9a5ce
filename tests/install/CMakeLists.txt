# Installs the package into a scratch prefix, then configures, builds and runs a tiny
# consumer project that only knows `find_package(hoclbf)`. Label `install`: the consumer is
# built with plain flags, so these tests are left out of sanitizer builds.
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(consumer_build ${CMAKE_CURRENT_BINARY_DIR}/consumer-build)
add_test(NAME install.package_installs
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
set_tests_properties(install.package_installs PROPERTIES FIXTURES_SETUP hoclbf_installed)
add_test(NAME install.consumer_configures
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/consumer -B ${consumer_build}
          -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
set_tests_properties(install.consumer_configures PROPERTIES
  FIXTURES_REQUIRED hoclbf_installed FIXTURES_SETUP hoclbf_consumer_configured)
add_test(NAME install.consumer_builds COMMAND ${CMAKE_COMMAND} --build ${consumer_build})
set_tests_properties(install.consumer_builds PROPERTIES
  FIXTURES_REQUIRED "hoclbf_installed;hoclbf_consumer_configured" FIXTURES_SETUP hoclbf_consumer_built)
add_test(NAME install.consumer_solves_lp COMMAND ${consumer_build}/consumer)
set_tests_properties(install.consumer_solves_lp PROPERTIES
  FIXTURES_REQUIRED hoclbf_consumer_built PASS_REGULAR_EXPRESSION "x = 1 1, status solved")
set_tests_properties(install.package_installs install.consumer_configures install.consumer_builds
  install.consumer_solves_lp PROPERTIES LABELS install)
