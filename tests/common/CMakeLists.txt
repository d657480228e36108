asapp_add_test(common_check_test SOURCES check_test.cc)
asapp_add_test(common_chi_square_test SOURCES chi_square_test.cc)
asapp_add_test(common_quote_test SOURCES quote_test.cc)
