# Benchmarks are programs (Google Benchmark), kept apart from the tests. Each prints its
# figures; run e.g. build/bin/bench_geometry --benchmark_repetitions=5.
function(agrivo_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  agrivo_set_warnings(${name})
endfunction()

agrivo_add_bench(bench_geometry SOURCES bench_geometry.cpp DEPS agrivo::geometry)
agrivo_add_bench(bench_material SOURCES bench_material.cpp DEPS agrivo::sim)
agrivo_add_bench(bench_render SOURCES bench_render.cpp DEPS agrivo::sim)
