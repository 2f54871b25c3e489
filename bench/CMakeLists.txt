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
# Fixed work for callgrind's instruction counts (a program, not a benchmark; see its header).
add_executable(render_frames render_frames.cpp)
target_link_libraries(render_frames PRIVATE agrivo::sim)
agrivo_set_warnings(render_frames)
# The image error of a coarser or finer relief against more sub-samples (see its header).
add_executable(render_quality render_quality.cpp)
target_link_libraries(render_quality PRIVATE agrivo::sim)
agrivo_set_warnings(render_quality)
# The ground raster's levels, sub-samples and frames against the march's (see its header).
add_executable(raster_stats raster_stats.cpp)
target_link_libraries(raster_stats PRIVATE agrivo::sim)
agrivo_set_warnings(raster_stats)
if(TARGET agrivo::odometry)
  agrivo_add_bench(bench_mono_ground SOURCES bench_mono_ground.cpp DEPS agrivo::io agrivo::odometry agrivo::sim)
  add_executable(eval_mono_ground eval_mono_ground.cpp)
  target_link_libraries(eval_mono_ground PRIVATE agrivo::io agrivo::odometry agrivo::sim)
  agrivo_set_warnings(eval_mono_ground)
endif()
if(TARGET agrivo::odometry)
  agrivo_add_bench(bench_stereo_down SOURCES bench_stereo_down.cpp DEPS agrivo::odometry agrivo::sim)
  # The acceptance table of the downward stereo odometer (a program, not a benchmark).
  add_executable(eval_stereo_down eval_stereo_down.cpp)
  target_link_libraries(eval_stereo_down PRIVATE agrivo::odometry agrivo::io agrivo::sim opencv_imgcodecs)
  agrivo_set_warnings(eval_stereo_down)
endif()
