# Autodiff is header-only (include/hoclbf/math/autodiff.hpp); its tests live here with the
# Lie-derivative code that relies on it.
hoclbf_add_test(control_autodiff_test SOURCES test_autodiff.cpp DEPENDS Eigen3::Eigen)
target_include_directories(control_autodiff_test PRIVATE ${PROJECT_SOURCE_DIR}/include)
if(TARGET hoclbf_control)
  hoclbf_add_test(control_lie_derivatives_test SOURCES test_lie_derivatives.cpp
    DEPENDS hoclbf::control)
endif()
if(TARGET hoclbf_control AND TARGET hoclbf_conic)
  hoclbf_add_test(control_example1_program_test SOURCES test_example1_program.cpp
    DEPENDS hoclbf::control)
endif()
if(TARGET hoclbf_control AND TARGET hoclbf_conic)
  hoclbf_add_test(control_controller_test SOURCES test_controller.cpp DEPENDS hoclbf::control)
  hoclbf_add_test(control_planner_test SOURCES test_planner.cpp DEPENDS hoclbf::control)
  # Program/workspace split (two threads), reference sources, switchable rows, atom table.
  hoclbf_add_test(control_program_test SOURCES test_program.cpp DEPENDS hoclbf::control)
  find_package(Threads REQUIRED)
  target_link_libraries(control_program_test PRIVATE Threads::Threads)
endif()
if(TARGET hoclbf_control AND TARGET hoclbf_conic)
  hoclbf_add_test(control_adaptive_cruise_test SOURCES test_adaptive_cruise.cpp
    DEPENDS hoclbf::control)
  # Two small user systems' per-step programs over many states (conic accuracy).
  hoclbf_add_test(control_tiny_programs_test SOURCES test_tiny_programs.cpp
    DEPENDS hoclbf::control)
endif()
if(TARGET hoclbf_control AND TARGET hoclbf_conic)
  # Nonlinear first class-K functions (CbfSpec::alpha1, braking_class_k).
  hoclbf_add_test(control_class_k_test SOURCES test_class_k.cpp DEPENDS hoclbf::control)
endif()
