# Google Benchmark executables, built with -DSTEREOBS_BUILD_BENCHMARKS=ON (./dev bench).
foreach(name volume_bench render_bench comparison_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE stereobs stereobs_warnings benchmark::benchmark)
endforeach()

# The same scene through VTK's CPU ray caster, off by default: the main build never needs VTK.
if(STEREOBS_VTK_BENCH)
  find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel RenderingCore RenderingVolume
               RenderingOpenGL2 RenderingVolumeOpenGL2)
  add_executable(vtk_compare vtk_compare.cpp)
  target_link_libraries(vtk_compare PRIVATE stereobs ${VTK_LIBRARIES})
  vtk_module_autoinit(TARGETS vtk_compare MODULES ${VTK_LIBRARIES})
endif()
