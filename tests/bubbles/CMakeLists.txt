# bubbles tests (drivers/bubbles, kernels/levelset, kernels/variable_poisson): one executable per label.
pmf_test(test_bubbles_unit unit levelset_test.cpp variable_poisson_test.cpp)
pmf_test(test_bubbles regression bubbles_test.cpp)
pmf_test(test_bubbles_capillary stability bubbles_capillary_test.cpp)
# B3 is not yet robust (issue 6): at 64×128 it reaches t = 3 with fields written (area 0.72 %) but
# goes non-finite without them; at 32×64 the area drifts 4.7 %. Run it with ctest -L long.
pmf_test(test_bubbles_stability long bubbles_stability_test.cpp)
