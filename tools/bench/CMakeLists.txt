# Benchmarks (not tests): run by hand, numbers go to docs/benchmarks.md.
add_executable(bench_curves bench_curves.cpp)
target_link_libraries(bench_curves PRIVATE turnstyle turnstyle_flags)
add_executable(bench_descriptors bench_descriptors.cpp)
target_link_libraries(bench_descriptors PRIVATE turnstyle turnstyle_flags)
add_executable(bench_eigs bench_eigs.cpp)
target_link_libraries(bench_eigs PRIVATE turnstyle_io turnstyle turnstyle_flags)
add_executable(bench_assignment bench_assignment.cpp)
target_link_libraries(bench_assignment PRIVATE turnstyle turnstyle_flags)
