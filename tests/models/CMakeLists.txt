# Models layer tests: one executable per file. The rocket model is header-only and needs only
# the math layer (integrators, quaternions).
hoclbf_add_test(models_rocket6dof_physics_test SOURCES rocket6dof_physics_test.cpp
  DEPENDS hoclbf::math)
hoclbf_add_test(models_rocket6dof_structure_test SOURCES rocket6dof_structure_test.cpp
  DEPENDS hoclbf::math)
hoclbf_add_test(models_rocket6dof_parameters_test SOURCES rocket6dof_parameters_test.cpp
  DEPENDS hoclbf::math)
# Integration with the controller's system description and Lie-derivative engine.
hoclbf_add_test(models_rocket6dof_system_test SOURCES rocket6dof_system_test.cpp
  DEPENDS hoclbf::control hoclbf::math)
# The true vehicle of a model-mismatch run against a hand computation of its ẋ.
hoclbf_add_test(models_rocket_mismatch_test SOURCES rocket_mismatch_test.cpp
  DEPENDS hoclbf::models hoclbf::math)
