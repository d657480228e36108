asapp_add_test(agent_local_step_test SOURCES local_step_test.cc)
asapp_add_test(agent_neighbour_cache_test SOURCES neighbour_cache_test.cc TIMEOUT 60)
asapp_add_test(agent_step_size_test SOURCES step_size_test.cc TIMEOUT 60)
asapp_add_test(agent_agent_test SOURCES agent_test.cc TIMEOUT 60)
