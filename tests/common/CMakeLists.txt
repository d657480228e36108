asapp_add_test(common_check_test SOURCES check_test.cc)
