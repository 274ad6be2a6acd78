# The stereobs library: one target, folders in pipeline order (see docs/architecture.md).
add_library(stereobs
  stereobs/core/config.cpp
  stereobs/core/error.cpp
  stereobs/core/files.cpp
  stereobs/core/interrupt.cpp
  stereobs/core/memory.cpp
  stereobs/core/normal_quantiles.cpp
  stereobs/core/parallel.cpp
  stereobs/core/philox_lanes.cpp
  stereobs/core/portable_math.cpp
  stereobs/core/process.cpp
  stereobs/core/progress.cpp
  stereobs/core/random.cpp
  stereobs/display/display_config.cpp
  stereobs/display/display_model.cpp
  stereobs/display/luminance.cpp
  stereobs/display/profile.cpp
  stereobs/io/atomic_file.cpp
  stereobs/io/config_json.cpp
  stereobs/io/dicom.cpp
  stereobs/io/nifti.cpp
  stereobs/io/npy.cpp
  stereobs/io/output_directory.cpp
  stereobs/io/render_metadata.cpp
  stereobs/io/stereo_images.cpp
  stereobs/io/volume_file.cpp
  stereobs/io/xlsx.cpp
  stereobs/object/backgrounds.cpp
  stereobs/object/blob_rows.cpp
  stereobs/object/collection.cpp
  stereobs/object/imaging_system.cpp
  stereobs/object/object_config.cpp
  stereobs/object/object_model.cpp
  stereobs/object/quantize.cpp
  stereobs/object/search_region.cpp
  stereobs/object/signals.cpp
  stereobs/object/volume.cpp
  stereobs/render/camera.cpp
  stereobs/render/packet_caster.cpp
  stereobs/render/ray_box.cpp
  stereobs/render/ray_caster.cpp
  stereobs/render/render_config.cpp
  stereobs/render/transfer_functions.cpp
  stereobs/render/transmittance.cpp
  stereobs/render/volume_sampler.cpp
  stereobs/render/voxel_ray.cpp
  stereobs/io/png.cpp
  stereobs/observer/channels.cpp
  stereobs/observer/hotelling.cpp
  stereobs/observer/kinds.cpp
  stereobs/observer/observer_config.cpp
  stereobs/observer/observer_set.cpp
  stereobs/observer/training.cpp
  stereobs/observer/roi.cpp
  stereobs/observer/scanning.cpp
  stereobs/stats/comparison.cpp
  stereobs/stats/estimation.cpp
  stereobs/stats/moments.cpp
  stereobs/stats/human_model.cpp
  stereobs/stats/lroc.cpp
  stereobs/stats/mrmc.cpp
  stereobs/stats/planning.cpp
  stereobs/stats/snr.cpp
  stereobs/study/comparisons.cpp
  stereobs/study/detection.cpp
  stereobs/study/partial_file.cpp
  stereobs/study/task.cpp
  stereobs/study/estimation.cpp
  stereobs/study/search.cpp
  stereobs/study/pipeline.cpp
  stereobs/study/plan.cpp
  stereobs/study/results.cpp
  stereobs/study/checkpoint.cpp
  stereobs/study/communicator.cpp
  stereobs/study/run.cpp
  stereobs/study/shards.cpp
  stereobs/study/study_config.cpp
  stereobs/readers/reader_study.cpp
  stereobs/readers/readings.cpp
  stereobs/readers/session.cpp
)
# Highway's foreach_target.h includes its file once per instruction set; in a batch it would
# include the other files' code with it.
# The three tasks each name their phases and units alike (Phase, kTrain, TestUnit, ...).
set_source_files_properties(stereobs/core/normal_quantiles.cpp stereobs/core/philox_lanes.cpp
                            stereobs/object/blob_rows.cpp
                            stereobs/object/quantize.cpp stereobs/render/packet_caster.cpp
                            stereobs/study/detection.cpp stereobs/study/estimation.cpp
                            stereobs/study/search.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(stereobs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(stereobs SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR} ${NIFTI_INCLUDE_DIR}
                                                   ${GDCM_INCLUDE_DIR})
target_link_libraries(stereobs
  PUBLIC TBB::tbb nlohmann_json::nlohmann_json hwy::hwy Eigen3::Eigen Boost::headers
  PRIVATE stereobs_warnings tomlplusplus::tomlplusplus ${NIFTI_IO_LIBRARY} ${NIFTI_ZNZ_LIBRARY}
          ZLIB::ZLIB PNG::PNG ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY})
target_compile_definitions(stereobs PUBLIC STEREOBS_VERSION="${PROJECT_VERSION}")
target_compile_definitions(stereobs PRIVATE STEREOBS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
