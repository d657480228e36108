# Filled in by the install test (find_package consumer).
