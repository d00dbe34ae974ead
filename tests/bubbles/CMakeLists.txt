# bubbles tests (drivers/bubbles, kernels/levelset, kernels/variable_poisson): one executable per label.
pmf_test(test_bubbles_unit unit levelset_test.cpp variable_poisson_test.cpp)
pmf_test(test_bubbles regression bubbles_test.cpp bubbles_merge_test.cpp)
pmf_test(test_bubbles_capillary stability bubbles_capillary_test.cpp)
pmf_test(test_bubbles_stability stability bubbles_stability_test.cpp)
