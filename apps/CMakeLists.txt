add_executable(stereobs_cli stereobs.cpp config_command.cpp volume_command.cpp render_command.cpp run_command.cpp
               display_profile_command.cpp plan_command.cpp mrmc_command.cpp
               reader_study_command.cpp reader_analysis.cpp)
set_target_properties(stereobs_cli PROPERTIES OUTPUT_NAME stereobs)
target_link_libraries(stereobs_cli PRIVATE stereobs stereobs_warnings CLI11::CLI11)
target_compile_definitions(stereobs_cli PRIVATE STEREOBS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(STEREOBS_SANITIZE)
  # The command line's own code under the sanitizers at -O0, in about two thirds of the compile
  # time of -O1: it parses and dispatches, and the library it calls keeps the build type's -O1.
  target_compile_options(stereobs_cli PRIVATE -O0)
endif()
if(STEREOBS_HAVE_MPI)
  target_sources(stereobs_cli PRIVATE mpi_session.cpp)
  target_link_libraries(stereobs_cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(stereobs_cli PRIVATE STEREOBS_WITH_MPI=1)
else()
  target_sources(stereobs_cli PRIVATE no_mpi_session.cpp)
endif()
# The reader study's server, with its page built into the binary (no file to install, nothing
# fetched at run time).
if(STEREOBS_HAVE_HTTP)
  set(web_files index.html 403.html app.js compose.js style.css)
  set(web_dir ${CMAKE_CURRENT_SOURCE_DIR}/reader_study_web)
  list(TRANSFORM web_files PREPEND ${web_dir}/ OUTPUT_VARIABLE web_paths)
  set(assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/reader_study_assets.cpp)
  string(REPLACE ";" "," web_list "${web_files}")
  # Made when CMake configures (again after an edit of the page), not by a build rule: a build
  # rule of this target would wait for the library to be linked, and with it the command
  # line's whole compilation. The file is replaced only when its bytes change.
  execute_process(
    COMMAND ${CMAKE_COMMAND} -DOUT=${assets_cpp}.new -DDIR=${web_dir} -DFILES=${web_list}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
    RESULT_VARIABLE embedded)
  if(NOT embedded EQUAL 0)
    message(FATAL_ERROR "embedding the reader study's page failed: ${embedded}")
  endif()
  configure_file(${assets_cpp}.new ${assets_cpp} COPYONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${web_paths}
                                                 ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake)
  target_sources(stereobs_cli PRIVATE reader_study_server.cpp ${assets_cpp})
  target_include_directories(stereobs_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(stereobs_cli PRIVATE PkgConfig::HTTPLIB)
  target_compile_definitions(stereobs_cli PRIVATE STEREOBS_WITH_HTTP=1)
endif()
