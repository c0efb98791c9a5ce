# Math layer tests: one executable per file (append new files with their own hoclbf_add_test).
hoclbf_add_test(math_quaternion_test SOURCES quaternion_test.cpp DEPENDS hoclbf::math)
hoclbf_add_test(math_rk4_test SOURCES rk4_test.cpp DEPENDS hoclbf::math)
hoclbf_add_test(math_dopri5_test SOURCES dopri5_test.cpp DEPENDS hoclbf::math)
hoclbf_add_test(math_format_test SOURCES format_test.cpp DEPENDS hoclbf::math)
