# The command line as a user meets it: exit status and messages of real invocations.
set(STEREOBS_BIN $<TARGET_FILE:stereobs_cli>)
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
set(TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)

function(cli_test name status pattern)
  add_test(NAME cli.${name} COMMAND ${EXPECT} ${status} ${pattern} -- ${ARGN})
endfunction()

cli_test(config_prints_the_full_default_configuration 0 "size = 256"
         ${STEREOBS_BIN} config)
add_test(NAME cli.printed_config_reads_back_unchanged
         COMMAND bash -c "set -e; mkdir -p ${TMP}; ${STEREOBS_BIN} config > ${TMP}/d.toml; \
                          ${STEREOBS_BIN} config --config ${TMP}/d.toml > ${TMP}/e.toml; \
                          cmp ${TMP}/d.toml ${TMP}/e.toml")
cli_test(config_shows_overrides 0 "size = 64"
         ${STEREOBS_BIN} config --set volume.size=64)

add_test(NAME cli.volume_writes_nifti_npy_and_json
         COMMAND bash -c "set -e; rm -rf ${TMP}/v; \
                          ${STEREOBS_BIN} volume --set volume.size=32 --out ${TMP}/v --index 4; \
                          test -s ${TMP}/v/volume.nii.gz; test -s ${TMP}/v/volume.npy; \
                          grep -q '\"shape\": \\[' ${TMP}/v/volume.json; \
                          grep -q '\"variance\"' ${TMP}/v/volume.json; \
                          grep -q '\"index\": 4' ${TMP}/v/volume.json")
add_test(NAME cli.volume_is_identical_on_one_and_two_threads
         COMMAND bash -c "set -e; \
                          rm -rf ${TMP}/t1 ${TMP}/t2; \
                          ${STEREOBS_BIN} volume --set volume.size=40 --threads 1 --out ${TMP}/t1; \
                          ${STEREOBS_BIN} volume --set volume.size=40 --threads 2 --out ${TMP}/t2; \
                          cmp ${TMP}/t1/volume.npy ${TMP}/t2/volume.npy")
add_test(NAME cli.volume_classes_differ
         COMMAND bash -c "set -e; \
                          rm -rf ${TMP}/a ${TMP}/p; \
                          ${STEREOBS_BIN} volume --set volume.size=32 --class absent --out ${TMP}/a; \
                          ${STEREOBS_BIN} volume --set volume.size=32 --class present --out ${TMP}/p; \
                          ! cmp -s ${TMP}/a/volume.npy ${TMP}/p/volume.npy")

cli_test(unknown_key_is_an_error 1 "unknown key 'volume.sise'.*did you mean 'volume.size'"
         ${STEREOBS_BIN} volume --set volume.sise=64 --out ${TMP}/x)
cli_test(negative_size_is_an_error 1 "volume.size must be an integer in \\[1, 4096\\], got -3"
         ${STEREOBS_BIN} volume --set volume.size=-3 --out ${TMP}/x)
cli_test(nan_parameter_is_an_error 1 "must be a finite number"
         ${STEREOBS_BIN} volume --set background.white.mean=nan --out ${TMP}/x)
cli_test(too_large_volume_says_what_it_needs 1 "needs 768.0 GiB of memory"
         ${STEREOBS_BIN} volume --set volume.size=4096 --set volume.voxel_type=float32 --out ${TMP}/x)
cli_test(missing_config_file_is_an_error fail "File does not exist"
         ${STEREOBS_BIN} volume --config /no/such/study.toml --out ${TMP}/x)
cli_test(bad_class_is_a_usage_error 2 "present|absent|not in"
         ${STEREOBS_BIN} volume --class maybe --out ${TMP}/x)
cli_test(missing_background_file_is_an_error 1 "background.file.path.*no such file"
         ${STEREOBS_BIN} volume --set background.type=file --set background.file.path=/no/v.nii --out ${TMP}/x)
file(WRITE ${TMP}/malformed.toml "[volume]\nsize = = 3\n")
cli_test(malformed_config_names_file_and_line 1 "malformed.toml:2: invalid TOML"
         ${STEREOBS_BIN} volume --config ${TMP}/malformed.toml --out ${TMP}/x)
file(WRITE ${TMP}/badtype.toml "[background]\ntype = \"lumpi\"\n")
cli_test(bad_choice_names_file_and_line 1 "badtype.toml:2: background.type must be one of"
         ${STEREOBS_BIN} volume --config ${TMP}/badtype.toml --out ${TMP}/x)
cli_test(unwritable_output_is_an_error 1 "cannot create output directory"
         ${STEREOBS_BIN} volume --set volume.size=16 --set signal.depth=8 --out /proc/stereobs)

# The example configurations load; the paper's equals the defaults.
add_test(NAME cli.paper_example_is_the_default_configuration
         COMMAND bash -c "set -e; ${STEREOBS_BIN} config | sed 's/^# (not given) //' > ${TMP}/default.toml; \
                          ${STEREOBS_BIN} config --config ${PROJECT_SOURCE_DIR}/examples/paper.toml \
                            | sed 's/^# (not given) //' > ${TMP}/paper.toml; \
                          cmp ${TMP}/default.toml ${TMP}/paper.toml")
add_test(NAME cli.lumpy_example_generates
         COMMAND ${EXPECT} 0 "mean 1[0-9][0-9]" -- ${STEREOBS_BIN} volume
                 --config ${PROJECT_SOURCE_DIR}/examples/lumpy.toml --set volume.size=64
                 --out ${TMP}/lumpy --force)

# stereobs render on a small scene.
set(SMALL_SCENE --set volume.size=48 --set signal.depth=6 --set camera.width=64 --set camera.height=48
                --set camera.focal_distance=144 --set camera.eye_separation=12)
add_test(NAME cli.render_writes_the_stereo_pair_and_its_metadata
         COMMAND bash -c "set -e; rm -rf ${TMP}/r; \
                          ${STEREOBS_BIN} render $<JOIN:${SMALL_SCENE}, > --out ${TMP}/r; \
                          for f in left.png right.png left.npy right.npy side_by_side_cross.png \
                                   side_by_side_parallel.png anaglyph.png meta.json; do \
                            test -s ${TMP}/r/$f; done; \
                          grep -q '\"delta_pixels\"' ${TMP}/r/meta.json; \
                          grep -q '\"pixel_left\"' ${TMP}/r/meta.json; \
                          grep -q '\"depth_1_over_e\"' ${TMP}/r/meta.json; \
                          grep -q '\"samples_saved_by_early_termination\"' ${TMP}/r/meta.json")
add_test(NAME cli.render_is_identical_on_one_and_two_threads
         COMMAND bash -c "set -e; \
                          ${STEREOBS_BIN} render $<JOIN:${SMALL_SCENE}, > --threads 1 --out ${TMP}/r1 --force; \
                          ${STEREOBS_BIN} render $<JOIN:${SMALL_SCENE}, > --threads 2 --out ${TMP}/r2 --force; \
                          cmp ${TMP}/r1/left.npy ${TMP}/r2/left.npy; cmp ${TMP}/r1/right.npy ${TMP}/r2/right.npy")
cli_test(render_refuses_a_camera_inside_the_volume 1 "camera.focal_distance.*inside or behind the volume"
         ${STEREOBS_BIN} render --set camera.focal_distance=50 --out ${TMP}/x)
cli_test(render_refuses_a_fractional_trim 1 "parallel_trim needs a whole number of pixels"
         ${STEREOBS_BIN} render --set camera.method=parallel_trim --out ${TMP}/x)
add_test(NAME cli.render_writes_the_displayed_pair_when_a_display_is_set
         COMMAND bash -c "set -e; rm -rf ${TMP}/rd; \
                          ${STEREOBS_BIN} render $<JOIN:${SMALL_SCENE}, > --set display.crosstalk=0.1 \
                            --set display.luminance=gsdf --out ${TMP}/rd; \
                          test -s ${TMP}/rd/displayed_left.npy; test -s ${TMP}/rd/displayed_anaglyph.png; \
                          grep -q 'crosstalk 0.1/0.1 in luminance' ${TMP}/rd/meta.json; \
                          rm -rf ${TMP}/ri; ${STEREOBS_BIN} render $<JOIN:${SMALL_SCENE}, > --out ${TMP}/ri; \
                          test ! -e ${TMP}/ri/displayed_left.npy")
cli_test(render_refuses_an_unsupported_bit_depth 1 "display.bits = 9: supported bit depths"
         ${STEREOBS_BIN} render --set display.bits=9 --out ${TMP}/x)

# stereobs run on a small study.
set(SMALL_STUDY --set volume.size=32 --set signal.depth=6 --set signal.size=3 --set camera.width=48
                --set camera.height=48 --set camera.fov_y=30 --set camera.focal_distance=96
                --set camera.eye_separation=12 --set observer.roi_size=5
                --set observer.volume_roi_size=3 --set study.images_per_class=200)
add_test(NAME cli.run_writes_results_statistics_and_covariances
         COMMAND bash -c "set -e; rm -rf ${TMP}/s; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --out ${TMP}/s | tee ${TMP}/s.log; \
                          grep -q 'hotelling:stereo' ${TMP}/s.log; \
                          test -s ${TMP}/s/results.json; test -s ${TMP}/s/summary.csv; \
                          test -s ${TMP}/s/points/000/statistics_hotelling_stereo_present.npy; \
                          test -s ${TMP}/s/points/000/covariance_stereo.png; \
                          test -s ${TMP}/s/points/000/example_anaglyph.png; \
                          grep -q '\"complete\": true' ${TMP}/s/results.json; \
                          /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_results.py ${TMP}/s")
add_test(NAME cli.run_results_are_identical_on_one_and_two_threads
         COMMAND bash -c "set -e; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --threads 1 --out ${TMP}/s1 --force; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --threads 2 --out ${TMP}/s2 --force; \
                          grep -v -e seconds -e threads -e peak_memory_bytes -e saved_at ${TMP}/s1/results.json > ${TMP}/s1.json; \
                          grep -v -e seconds -e threads -e peak_memory_bytes -e saved_at ${TMP}/s2/results.json > ${TMP}/s2.json; \
                          cmp ${TMP}/s1.json ${TMP}/s2.json; \
                          cmp ${TMP}/s1/points/000/statistics_cho_left_absent.npy \
                              ${TMP}/s2/points/000/statistics_cho_left_absent.npy")
set_tests_properties(cli.run_results_are_identical_on_one_and_two_threads PROPERTIES DEPENDS
                     cli.run_writes_results_statistics_and_covariances)
add_test(NAME cli.run_refuses_an_existing_study_without_force
         COMMAND ${EXPECT} 1 "already holds a study \\(results.json\\).*--force" --
                 ${STEREOBS_BIN} run ${SMALL_STUDY} --out ${TMP}/s)
set_tests_properties(cli.run_refuses_an_existing_study_without_force PROPERTIES DEPENDS
                     cli.run_writes_results_statistics_and_covariances)
cli_test(run_says_how_many_images_an_observer_needs 1 "needs at least 1032 training images"
         ${STEREOBS_BIN} run --set study.images_per_class=100 --out ${TMP}/few)
cli_test(run_refuses_an_unknown_observer 1 "observer.list must be a list of strings, each one of"
         ${STEREOBS_BIN} run --set "observer.list=[\"ideal:stereo\"]" --out ${TMP}/bad)

# Sweeps and the report.
add_test(NAME cli.crosstalk_sweep_on_the_zero_parallax_plane_keeps_the_stereo_snr
         COMMAND bash -c "set -e; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --set signal.depth=16 \
                            --set signal.amplitude=30 --set render.termination=0 --set transfer.alpha0=0.02 \
                            --set 'sweep.display.crosstalk=[0, 0.1, 0.3]' --out ${TMP}/zp --force; \
                          /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_sweep.py ${TMP}/zp same")
add_test(NAME cli.crosstalk_sweep_with_disparity_and_clipping_changes_the_stereo_snr
         COMMAND bash -c "set -e; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --set signal.amplitude=30 \
                            --set camera.eye_separation=30 --set display.bits=8 \
                            --set 'sweep.display.crosstalk=[0, 0.3]' --out ${TMP}/dc --force; \
                          /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_sweep.py ${TMP}/dc different")
add_test(NAME cli.crosstalk_sweep_on_a_display_that_clips_changes_the_stereo_snr
         COMMAND bash -c "set -e; \
                          ${STEREOBS_BIN} run --no-report $<JOIN:${SMALL_STUDY}, > --set signal.depth=16 \
                            --set signal.amplitude=30 --set render.termination=0 --set transfer.alpha0=0.2 \
                            --set display.bits=8 --set 'sweep.display.crosstalk=[0, 0.6]' --out ${TMP}/cl --force; \
                          /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_sweep.py ${TMP}/cl different")
add_test(NAME cli.report_builds_and_every_figure_it_references_exists
         COMMAND bash -c "set -e; rm -f ${TMP}/zp/report.html; ${STEREOBS_BIN} report ${TMP}/zp; \
                          test -s ${TMP}/zp/report.html; n=0; \
                          for f in $(grep -o 'src=\"[^\"]*\"' ${TMP}/zp/report.html | sed 's/src=\"//; s/\"$//'); do \
                            test -s ${TMP}/zp/$f || { echo missing $f; exit 1; }; n=$((n+1)); done; \
                          echo $n figures; test $n -ge 10")
set_tests_properties(cli.report_builds_and_every_figure_it_references_exists PROPERTIES DEPENDS
                     cli.crosstalk_sweep_on_the_zero_parallax_plane_keeps_the_stereo_snr)
cli_test(sweep_over_a_non_numeric_field_is_an_error 1 "cannot sweep background.type: only numeric fields"
         ${STEREOBS_BIN} run "--set" "sweep.background.type=[1, 2]" --out ${TMP}/bad)
cli_test(sweep_over_an_unknown_key_is_an_error 1 "sweep over an unknown key"
         ${STEREOBS_BIN} run "--set" "sweep.display.crosstalkk=[0, 1]" --out ${TMP}/bad)
cli_test(sweep_value_out_of_range_is_an_error 1 "display.crosstalk must be a number in \\[0, 1\\], got 1.5"
         ${STEREOBS_BIN} run "--set" "sweep.display.crosstalk=[0, 1.5]" --out ${TMP}/bad)
foreach(example paper lumpy crosstalk_sweep stereo_angle_sweep crosstalk_comparison readers estimation
        search)
  add_test(NAME cli.example_${example}_loads
           COMMAND ${STEREOBS_BIN} config --config ${PROJECT_SOURCE_DIR}/examples/${example}.toml)
endforeach()

# What a user can rely on after each kind of failure (docs/reliability.md): signals, SIGKILL,
# --force over a finished study, two runs at once, a full disk, bad statistics, conventions.
foreach(case stop_signals_keep_finished_points second_signal_exits_at_once
             sigkill_at_any_moment_leaves_the_last_saved_state
             force_over_a_complete_study_leaves_old_or_new
             second_run_into_the_same_directory_is_refused full_disk_leaves_no_half_written_file
             volume_and_render_replace_whole_outputs force_never_replaces_a_foreign_directory
             config_in_results_reruns_identically degenerate_statistics_are_a_failed_point_not_nan
             command_line_conventions memory_limits_are_checked_before_allocating)
  add_test(NAME cli.reliability.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reliability.py ${STEREOBS_BIN}
                   ${TMP}/reliability ${case})
  set_tests_properties(cli.reliability.${case} PROPERTIES TIMEOUT 300)
endforeach()
cli_test(config_applies_the_cross_field_checks 1 "give either display.crosstalk"
         ${STEREOBS_BIN} config --set display.crosstalk=0.1 --set display.crosstalk_left=0.2)
add_test(NAME cli.printed_config_with_per_eye_crosstalk_and_an_angle_reads_back
         COMMAND bash -c "set -e; mkdir -p ${TMP}; \
                          ${STEREOBS_BIN} config --set display.crosstalk_left=0.2 \
                            --set camera.stereo_angle=0 > ${TMP}/pe.toml; \
                          ${STEREOBS_BIN} config --config ${TMP}/pe.toml > ${TMP}/pe2.toml; \
                          cmp ${TMP}/pe.toml ${TMP}/pe2.toml; \
                          grep -q '^# (not given) crosstalk = 0.0' ${TMP}/pe.toml; \
                          grep -q '^stereo_angle = 0.0' ${TMP}/pe.toml")
cli_test(background_file_that_is_a_directory_says_so 1 "background.file.path.*is a directory"
         ${STEREOBS_BIN} volume --set background.type=file --set background.file.path=${TMP}
         --out ${TMP}/never)

# Paired comparisons between sweep points and between observers (docs/observers.md).
foreach(case null known_effect unpaired_and_reference)
  add_test(NAME cli.comparisons.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/comparisons.py ${STEREOBS_BIN}
                   ${TMP}/comparisons ${case})
endforeach()
add_test(NAME cli.example_crosstalk_comparison_runs_and_compares_with_its_reference
         COMMAND bash -c "set -e; rm -rf ${TMP}/cc; \
                          ${STEREOBS_BIN} run --config ${PROJECT_SOURCE_DIR}/examples/crosstalk_comparison.toml \
                            $<JOIN:${SMALL_STUDY}, > --out ${TMP}/cc > ${TMP}/cc.log; \
                          grep -q 'display.crosstalk = 0.2 vs display.crosstalk = 0.0, hotelling:left: AUC difference' ${TMP}/cc.log; \
                          grep -q '\"reference_label\": \"display.crosstalk = 0.0\"' ${TMP}/cc/results.json; \
                          test -s ${TMP}/cc/comparisons.csv; test -s ${TMP}/cc/figures/forest_auc.png")
cli_test(compare_reference_must_name_a_sweep_point 1 "no sweep point has these values. the points are: display.crosstalk = 0.0. display.crosstalk = 0.2"
         ${STEREOBS_BIN} config "--set" "sweep.display.crosstalk=[0, 0.2]" "--set" "compare.reference=display.crosstalk = 0.5")
cli_test(compare_reference_must_name_swept_keys 1 "'camera.width' is not a swept key"
         ${STEREOBS_BIN} run "--set" "sweep.display.crosstalk=[0, 0.2]" "--set" "compare.reference=camera.width = 3" --out ${TMP}/never)

# Results stay the same bytes (pinned_results.json): the stage interfaces may change shape,
# the numbers they give may not.
foreach(case cho_noise resub fullframes display trim wholevol)
  add_test(NAME cli.pinned.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pinned.py ${STEREOBS_BIN} ${case}
                   ${TMP})
  set_tests_properties(cli.pinned.${case} PROPERTIES TIMEOUT 300)
endforeach()

# The lumpy example as a study: calibrated (AUC neither 0.5 nor 1), no clipping, stereo ahead.
add_test(NAME cli.lumpy_example_study_is_neither_chance_nor_certainty
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lumpy.py ${STEREOBS_BIN}
                 ${PROJECT_SOURCE_DIR}/examples/lumpy.toml ${TMP})
set_tests_properties(cli.lumpy_example_study_is_neither_chance_nor_certainty PROPERTIES TIMEOUT 600)

# Clipping is counted and warned about once, on the console and in the files.
cli_test(volume_warns_when_the_background_clips 0 "warning: .* of the background.s voxels fall outside"
         ${STEREOBS_BIN} volume --set volume.size=32 --set background.type=lumpy
         --set background.lumpy.amplitude=400 --set background.lumpy.density=100000
         --out ${TMP}/clipping --force)
add_test(NAME cli.run_warns_once_when_the_backgrounds_clip
         COMMAND bash -c "set -e; rm -rf ${TMP}/clip_run; \
                          ${STEREOBS_BIN} run --no-report --set volume.size=64 --set observer.roi_size=6 \
                            --set observer.volume_roi_size=3 --set study.images_per_class=200 \
                            --set background.white.stddev=80 --set compare.resamples=100 \
                            --set sweep.signal.amplitude=[8,9] \
                            --out ${TMP}/clip_run 2> ${TMP}/clip_run.err > /dev/null; \
                          test $(grep -c 'warning: .*clipped' ${TMP}/clip_run.err) -eq 1; \
                          /usr/bin/python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); \
                            assert len(r[\"warnings\"]) == 2, r[\"warnings\"]; \
                            assert r[\"points\"][0][\"diagnostics\"][\"clipped_fraction\"] > 0.001' \
                            ${TMP}/clip_run/results.json")

# Collection backgrounds (NIfTI, NPY, DICOM series written by the tests) and NIfTI in nibabel.
foreach(case reads_nifti_npy_and_dicom study_records_draws_and_masks
             bad_series_are_errors_naming_the_file damaged_members_are_errors_never_crashes
             nifti_loads_in_nibabel_with_the_documented_affine
             example_runs_on_a_made_collection)
  add_test(NAME cli.collection.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/collection.py ${STEREOBS_BIN}
                   ${PROJECT_SOURCE_DIR} ${TMP} ${case})
  set_tests_properties(cli.collection.${case} PROPERTIES TIMEOUT 600)
endforeach()

# Beyond one process (docs/cluster.md): array-job shards merged back and stopped studies
# resumed equal one uninterrupted run; with MPI, so do 1, 2 and 3 ranks, and a failing or
# killed rank ends the whole job.
set(CLUSTER_CASES shards_by_points_merge_to_one_run shards_by_images_merge_to_one_run
                  merged_report_is_the_report_of_one_run
                  bad_shard_sets_are_refused damaged_shard_files_are_refused
                  resume_after_stops_at_several_moments
                  estimation_shards_and_resume_as_detection_does
                  search_shards_and_resume_as_detection_does
                  estimation_point_that_fails_is_recorded_and_the_others_go_on
                  merge_reads_no_image_data)
if(STEREOBS_HAVE_MPI)
  list(APPEND CLUSTER_CASES mpi_is_identical_on_any_ranks_and_threads
       mpi_estimation_is_identical_on_any_ranks
       mpi_rank_error_ends_the_job_with_its_message
       mpi_killed_rank_ends_the_job_and_the_study_resumes mpi_stop_and_resume_on_other_ranks)
endif()
# The uninterrupted runs the cases compare with are made once, before any case starts.
add_test(NAME cli.cluster.references
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster.py ${STEREOBS_BIN}
                 ${TMP}/cluster-references-setup references)
set_tests_properties(cli.cluster.references PROPERTIES TIMEOUT 600
                     FIXTURES_SETUP cluster_references)
foreach(case ${CLUSTER_CASES})
  add_test(NAME cli.cluster.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster.py ${STEREOBS_BIN}
                   ${TMP}/cluster-${case} ${case} ${STEREOBS_MPIRUN})
  set_tests_properties(cli.cluster.${case} PROPERTIES TIMEOUT 600)
endforeach()
# Only the cases that compare with them wait for the references: the refused and damaged shard
# sets also run under the sanitizers, where the references would cost minutes.
foreach(case mpi_is_identical_on_any_ranks_and_threads mpi_rank_error_ends_the_job_with_its_message
             mpi_killed_rank_ends_the_job_and_the_study_resumes mpi_stop_and_resume_on_other_ranks
             mpi_estimation_is_identical_on_any_ranks shards_by_points_merge_to_one_run
             shards_by_images_merge_to_one_run merged_report_is_the_report_of_one_run
             estimation_shards_and_resume_as_detection_does resume_after_stops_at_several_moments)
  if(TEST cli.cluster.${case})
    set_tests_properties(cli.cluster.${case} PROPERTIES FIXTURES_REQUIRED cluster_references)
  endif()
endforeach()
string(REPLACE ";" " " SMALL_STUDY_ARGS "${SMALL_STUDY}")
# The array-job example on one machine (small images), and its check that can fail.
add_test(NAME cli.cluster.example_shards_locally_merge_to_one_run
         COMMAND ${CMAKE_COMMAND} -E env STEREOBS=${STEREOBS_BIN}
                 bash ${PROJECT_SOURCE_DIR}/examples/cluster/shards_locally.sh ${TMP}/shards-example
                 --set volume.size=48 --set study.images_per_class=1100)
set_tests_properties(cli.cluster.example_shards_locally_merge_to_one_run PROPERTIES TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "merged-images: the same results as")
add_test(NAME cli.cluster.same_results_tells_two_studies_apart
         COMMAND bash -c "set -e; mkdir -p ${TMP}; \
                          ${STEREOBS_BIN} run --no-report --out ${TMP}/sr-a --force ${SMALL_STUDY_ARGS} > /dev/null; \
                          ${STEREOBS_BIN} run --no-report --out ${TMP}/sr-b --force ${SMALL_STUDY_ARGS} \
                            --set study.seed=5 > /dev/null; \
                          ! /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/same_results.py \
                            ${TMP}/sr-a ${TMP}/sr-b")

# Display profiles (docs/display.md): the command prints and plots one; a study runs on a shipped
# one from the command line and records its file; a bad one names its file and line.
add_test(NAME cli.display_profile_prints_and_plots
         COMMAND bash -c "set -e; rm -rf ${TMP}/dp; \
                          ${STEREOBS_BIN} display-profile negative_crosstalk --out ${TMP}/dp > ${TMP}/dp.txt; \
                          grep -q 'profile: Overdriven LCD' ${TMP}/dp.txt; \
                          grep -q 'negative down to -' ${TMP}/dp.txt; \
                          grep -q 'system crosstalk' ${TMP}/dp.txt; \
                          test -s ${TMP}/dp/profile.png; grep -q leakage ${TMP}/dp/profile.json; \
                          test -z \"$(ls -A ${TMP}/dp | grep stereobs-tmp)\"")
add_test(NAME cli.run_on_a_shipped_display_profile_records_it
         COMMAND bash -c "set -e; rm -rf ${TMP}/prof; \
                          ${STEREOBS_BIN} run --no-report --out ${TMP}/prof --threads 2 \
                            --set display.profile='\"active_shutter\"' \
                            --set study.images_per_class=1100 > ${TMP}/prof.txt; \
                          grep -q 'display: profile .Active shutter' ${TMP}/prof.txt || \
                            grep -q 'Active shutter' ${TMP}/prof/results.json; \
                          /usr/bin/python3 -c \"import json; d = json.load(open('${TMP}/prof/results.json')); \
                            assert d['complete'] and not d['failed_points'], d; \
                            assert d['display_profile']['name'].startswith('Active shutter'); \
                            assert 'row_scale_left' in d['display_profile']['toml']; \
                            assert d['points'][0]['diagnostics']['pixel_units'] == 'cd/m^2'\"")
file(WRITE ${TMP}/bad_profile.toml "name = \"x\"\nsource = \"y\"\n[luminance]\ngray = [0.0, 0.5, 1.0]\nleft = [1.0, 60.0, 50.0]\n")
cli_test(bad_display_profile_names_file_and_line 1
         "bad_profile.toml:5: display profile: luminance.left must rise with the gray level"
         ${STEREOBS_BIN} run --out ${TMP}/x --set display.profile=${TMP}/bad_profile.toml)
# Values whose results would overflow are refused naming the key or the file: nothing that is
# not a finite number is ever written with status 0 (docs/reliability.md).
file(WRITE ${TMP}/bright_profile.toml "name = \"x\"\nsource = \"y\"\n[luminance]\ngray = [0.0, 1.0]\nleft = [1.0, 1e308]\n")
cli_test(display_profile_beyond_any_display_is_refused 1
         "bright_profile.toml:5: display profile: luminance.left reaches .* cd/m\\^2, beyond the 1000000"
         ${STEREOBS_BIN} display-profile ${TMP}/bright_profile.toml)
file(WRITE ${TMP}/ambient_profile.toml "name = \"x\"\nsource = \"y\"\nambient = 1e308\n[luminance]\nmodel = \"gamma\"\nl_min = 0.5\nl_max = 300.0\n")
cli_test(display_profile_ambient_beyond_any_display_is_refused 1
         "display profile: ambient must be at most 1000000 cd/m\\^2"
         ${STEREOBS_BIN} render --out ${TMP}/x --set display.profile=${TMP}/ambient_profile.toml)
foreach(key background.white.mean signal.amplitude imaging.noise_stddev)
  cli_test(volume_with_${key}_that_would_overflow_is_refused 1
           "${key} must be a number in \\[.*1e\\+15\\], got 1e\\+300"
           ${STEREOBS_BIN} volume --out ${TMP}/x --set volume.voxel_type=float32 --set ${key}=1e300)
endforeach()
cli_test(render_that_overflows_the_display_is_refused 1
         "the displayed left image holds a value that is not a finite number"
         ${STEREOBS_BIN} render --out ${TMP}/overflow --force --set volume.size=32 --set volume.voxel_type=float32
         --set background.white.mean=1e15 --set display.luminance=gamma --set display.gamma=10)
add_test(NAME cli.volume_file_beyond_what_renders_keep_finite_is_refused
         COMMAND bash -c "/usr/bin/python3 -c \"import numpy as np; np.save('${TMP}/huge.npy', np.full((8, 8, 8), 3e38, np.float32))\"; \
                          ! ${STEREOBS_BIN} render --out ${TMP}/huge --set background.type=file \
                            --set background.file.path=${TMP}/huge.npy --set signal.depth=4 \
                            --set signal.size=1 2> ${TMP}/huge.err; \
                          grep -q 'voxel (0, 0, 0) is 3e+38, beyond the 1e15' ${TMP}/huge.err; \
                          test ! -e ${TMP}/huge/left.npy")
# Paths that are not regular files are errors naming them, never a read that blocks; damaged
# JSON is described in words; a configuration whose quantiles overflow is refused up front.
add_test(NAME cli.fifos_and_devices_as_inputs_are_errors_not_hangs
         COMMAND bash -c "set -e; rm -rf ${TMP}/fifo; mkdir -p ${TMP}/fifo; mkfifo ${TMP}/fifo/p.toml; \
                          ln -s /dev/zero ${TMP}/fifo/z.toml; \
                          for args in 'display-profile ${TMP}/fifo/p.toml' \
                                      'render --out ${TMP}/fifo/o --set display.profile=${TMP}/fifo/p.toml' \
                                      'config --config ${TMP}/fifo/p.toml' 'config --config ${TMP}/fifo/z.toml'; do \
                            if timeout 20 ${STEREOBS_BIN} $args 2> ${TMP}/fifo/err; then exit 1; fi; \
                            grep -Eq 'is a FIFO|is a device' ${TMP}/fifo/err || { cat ${TMP}/fifo/err; exit 1; }; \
                          done")
add_test(NAME cli.resume_from_damaged_results_is_described_in_words
         COMMAND bash -c "set -e; rm -rf ${TMP}/rs; mkdir -p ${TMP}/rs; \
                          for content in '' '{\"points\": ['; do \
                            printf '%s' \"$content\" > ${TMP}/rs/results.json; \
                            if ${STEREOBS_BIN} run --resume ${TMP}/rs 2> ${TMP}/rs.err; then exit 1; fi; \
                            grep -Eq 'cannot be read as a study.s results: it (is empty or not JSON|is not valid JSON \\(cut short)' ${TMP}/rs.err; \
                            ! grep -q 'json.exception' ${TMP}/rs.err; \
                          done")
cli_test(confidence_whose_quantiles_overflow_is_refused 1
         "observer.confidence must be a number in \\(0, 0.999999999\\]"
         ${STEREOBS_BIN} run --out ${TMP}/x --set observer.confidence=0.9999999999999999)
add_test(NAME cli.one_voxel_background_file_names_the_file
         COMMAND bash -c "/usr/bin/python3 -c \"import numpy as np; np.save('${TMP}/one.npy', np.zeros((1, 1, 1), np.float32))\"; \
                          ! ${STEREOBS_BIN} volume --out ${TMP}/one --set background.type=file \
                            --set background.file.path=${TMP}/one.npy 2> ${TMP}/one.err; \
                          grep -q 'the 1 x 1 x 1 voxels of background.file.path' ${TMP}/one.err")
cli_test(pass_without_shard_is_a_usage_error 2 "--pass requires --shard"
         ${STEREOBS_BIN} run --out ${TMP}/x --pass train)
add_test(NAME cli.empty_shard_is_a_usage_error
         COMMAND bash -c "${STEREOBS_BIN} run --out ${TMP}/x --shard '' 2> ${TMP}/shard.err; \
                          test $? -eq 2 && grep -q 'shard needs K/N' ${TMP}/shard.err")
cli_test(display_profile_conflicting_key_is_an_error 1 "display.crosstalk.*is given by display.profile"
         ${STEREOBS_BIN} run --out ${TMP}/x --set display.profile=passive_polarized --set display.crosstalk=0.1)
# The readers example: every observer has its efficiency, none beats the Hotelling observer of
# its view beyond its interval, and the report shows the channels.
add_test(NAME cli.example_readers_runs_with_efficiencies
         COMMAND bash -c "set -e; rm -rf ${TMP}/readers; \
                          ${STEREOBS_BIN} run --config ${PROJECT_SOURCE_DIR}/examples/readers.toml \
                            --set study.images_per_class=1100 --out ${TMP}/readers > ${TMP}/readers.log; \
                          grep -q 'eff. held-out' ${TMP}/readers.log; \
                          /usr/bin/python3 -c \"import json; d = json.load(open('${TMP}/readers/results.json')); \
                            obs = {o['name']: o for o in d['points'][0]['observers']}; \
                            assert all('efficiency_held_out' in o for o in obs.values()), obs.keys(); \
                            assert all(('efficiency_ideal' in o) == (o['snr']['correction'] == 'hotelling') for o in obs.values()); \
                            assert all(o['snr']['corrected'] <= obs['hotelling:' + o['view']]['snr']['ci'][1] for o in obs.values()); \
                            assert obs['npwe:left']['snr']['correction'] == 'held-out'; \
                            assert 'channels' in obs['bcho:stereo'] and 'template' in obs['cho:volume']\"; \
                          test -s ${TMP}/readers/figures/channels_points_000.png")
set_tests_properties(cli.example_readers_runs_with_efficiencies PROPERTIES TIMEOUT 300)
# The search task on the default scene (docs/search.md), with fewer images: every figure
# recomputed from the point's files, the RJafroc workbook read back, the report's figures.
add_test(NAME cli.search_task_runs_on_the_default_scene
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/search.py ${STEREOBS_BIN} ${TMP})
set_tests_properties(cli.search_task_runs_on_the_default_scene PROPERTIES TIMEOUT 300)
# The estimation task on the default scene (docs/estimation.md), with fewer images: bounds for
# every input, estimates and true depths as files, the report's figure.
add_test(NAME cli.estimation_task_runs_on_the_default_scene
         COMMAND bash -c "set -e; rm -rf ${TMP}/est; \
                          ${STEREOBS_BIN} run --out ${TMP}/est --threads 2 --set study.task=estimation \
                            --set signal.amplitude=40 --set signal.sampling=partial_volume \
                            --set estimation.points=3 \
                            --set estimation.images_per_point=600 --set estimation.train_images=1100 \
                            --set estimation.test_images=300 \
                            --set 'sweep.display.noise_stddev=[0.0, 0.02]' > ${TMP}/est.log; \
                          grep -q 'estimation of depth' ${TMP}/est.log; \
                          /usr/bin/python3 -c \"import json; d = json.load(open('${TMP}/est/results.json')); \
                            assert d['task'] == 'estimation' and d['complete'], d.keys(); \
                            e = d['points'][0]['estimation']; \
                            assert e['parameters'] == ['depth', 'offset_x'], e['parameters']; \
                            ins = {i['input']: i for i in e['inputs']}; \
                            assert sorted(ins) == ['left', 'right', 'stereo', 'volume']; \
                            assert all(len(i['bound']) == 3 for i in ins.values()); \
                            b = ins['stereo']['bound'][1]; \
                            assert b['others_unknown']['bounded'] and b['others_unknown']['std_dev'] >= b['alone']['std_dev'] * 0.999; \
                            assert ins['stereo']['linear']['n'] == 300 and ins['stereo']['ml']['n'] == 300; \
                            assert ins['stereo']['ml_covariance_dof'] == 1099 + 599; \
                            assert all('efficiency' in b['ml'] for b in ins['left']['bound']); \
                            g = {x['eye']: x['by_depth'] for x in e['stereo_gain']}; \
                            assert sorted(g) == ['left', 'right'] and len(g['left']) == 3, g; \
                            assert all(x['defined'] and x['ci'][0] <= x['ratio'] <= x['ci'][1] for x in g['left']), g; \
                            assert ins['left']['bound'][1]['stereo_gain']['ratio'] == g['left'][1]['ratio']; \
                            c = d['comparisons']; \
                            assert len(c['within_points']) == 8 and all(x['paired'] for x in c['within_points']); \
                            assert len(c['between_points']) == 8 and all(x['paired'] for x in c['between_points']), c\"; \
                          grep -q 'stereo / eye' ${TMP}/est.log; \
                          test -s ${TMP}/est/points/000/estimates_stereo_ml.npy; \
                          test -s ${TMP}/est/figures/stereo_gain_points_000.png; \
                          test -s ${TMP}/est/points/000/truth_depth.npy; test -s ${TMP}/est/estimation.csv; \
                          test -s ${TMP}/est/figures/estimation_points_000.png")
set_tests_properties(cli.estimation_task_runs_on_the_default_scene PROPERTIES TIMEOUT 300)
# The bound does not depend on the finite-difference step: at h and h / 4 on the default
# scene (the estimation example, fewer images), every input's bound at each reference depth lies
# inside the other step's interval. (A sphere sampled at voxel centres fails this: its bound
# halves from h = 1 to 0.25, docs/estimation.md.)
add_test(NAME cli.estimation_bound_is_the_same_at_step_h_and_h_over_4
         COMMAND bash -c "set -e; rm -rf ${TMP}/step; \
                          for h in 0.25 0.0625; do \
                            ${STEREOBS_BIN} run --no-report --out ${TMP}/step/$h --threads 2 \
                              --config ${PROJECT_SOURCE_DIR}/examples/estimation.toml \
                              --set estimation.step=$h --set estimation.points=2 \
                              --set estimation.images_per_point=600 --set estimation.train_images=600 \
                              --set estimation.test_images=2 > /dev/null; \
                          done; \
                          /usr/bin/python3 -c \"import json; \
                            a, b = [{i['input']: i['bound'] for i in json.load(open('${TMP}/step/' + h + '/results.json'))['points'][0]['estimation']['inputs']} for h in ('0.25', '0.0625')]; \
                            assert sorted(a) == ['left', 'right', 'stereo', 'volume'], a.keys(); \
                            pairs = [(x[k], y[k], n) for n in a for x, y in zip(a[n], b[n]) for k in ('alone', 'others_unknown')]; \
                            bad = [(n, p['std_dev'], q['std_dev'], p['ci'], q['ci']) for p, q, n in pairs \
                                   if not (p['ci'][0] <= q['std_dev'] <= p['ci'][1] and q['ci'][0] <= p['std_dev'] <= q['ci'][1])]; \
                            assert not bad, bad; print(len(pairs), 'bounds agree')\"")
set_tests_properties(cli.estimation_bound_is_the_same_at_step_h_and_h_over_4 PROPERTIES TIMEOUT 300)
cli_test(estimation_refuses_a_signal_with_no_derivative 1
         "signal.sampling = \"centre\" \\(the default\\): a sphere sampled at voxel centres has no derivative in depth"
         ${STEREOBS_BIN} run --out ${TMP}/x --set study.task=estimation)
cli_test(estimation_refuses_an_input_named_twice 1 "names 'stereo' twice"
         ${STEREOBS_BIN} run --out ${TMP}/x --set study.task=estimation
         --set signal.sampling=partial_volume "--set" "estimation.views=[\"stereo\", \"stereo\"]")

# A new user's first day (docs/study.md, docs/configuration.md, docs/display.md): warnings
# before results mislead, refusals that leave nothing behind, entry points as documented.
foreach(case negative_luminance estimation_counts_refused_first shard_with_no_work dev_run_out
             readme_mpirun relative_paths unread_keys anisotropic_file plan_predicts_the_study
             training_diagnostic interchange channel_shapes)
  add_test(NAME cli.first_day.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/first_day.py ${STEREOBS_BIN}
                   ${PROJECT_SOURCE_DIR} ${TMP} ${case})
endforeach()

# Packaging and citation (docs/python.md): the license, CITATION.cff, and the module installed
# with pip from the checkout into a venv, used from another directory.
foreach(case license_and_citation pip_install)
  add_test(NAME cli.distribution.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/distribution.py ${PROJECT_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR} ${TMP} ${case})
endforeach()
set_tests_properties(cli.distribution.pip_install PROPERTIES TIMEOUT 900)

# The report as a reader opens it, in Debian's headless chromium (docs/study.md#the-report).
foreach(case detection estimation)
  add_test(NAME cli.report_in_a_browser.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report_browser.py ${STEREOBS_BIN}
                   ${PROJECT_SOURCE_DIR} ${TMP} ${case})
  set_tests_properties(cli.report_in_a_browser.${case} PROPERTIES TIMEOUT 600)
endforeach()

# Multi-reader multi-case analysis (docs/mrmc.md): published data and a study's observers.
foreach(case van_dyke_gives_the_published_analysis model_observers_of_a_study_are_readers
             incomplete_readings_are_refused_in_words)
  add_test(NAME cli.mrmc.${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mrmc.py ${STEREOBS_BIN}
                   ${TMP}/mrmc ${case})
endforeach()

# The reader study (docs/readers.md): its server in Debian's headless chromium as readers use
# it, every presentation mode pixel for pixel, and hostile requests over raw HTTP.
if(STEREOBS_HAVE_HTTP)
  foreach(case session modes bad_requests two_afc from_finished_study time_limit)
    add_test(NAME cli.reader_study.${case}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reader_study.py ${STEREOBS_BIN}
                     ${PROJECT_SOURCE_DIR} ${TMP}/reader_study ${case})
    set_tests_properties(cli.reader_study.${case} PROPERTIES TIMEOUT 600)
  endforeach()
endif()
if(STEREOBS_HAVE_HTTP)
  # docs/readers.md's worked example, on a small scene: make, serve, simulated readers, mrmc.
  add_test(NAME cli.reader_study.worked_example
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/reader_study/worked_example.py
                   --stereobs ${STEREOBS_BIN} --out ${TMP}/reader_study/worked_example
                   --readers 3 --cases 6
                   --set volume.size=32 --set signal.depth=6 --set signal.size=3
                   --set camera.width=48 --set camera.height=48 --set camera.fov_y=30
                   --set camera.focal_distance=96 --set camera.eye_separation=12
                   --set observer.roi_size=5 --set observer.volume_roi_size=3
                   --set study.images_per_class=200 --set observer.lg_width=3
                   --set observer.channel_count=3)
  set_tests_properties(cli.reader_study.worked_example PROPERTIES
                       PASS_REGULAR_EXPRESSION "internal noise .* at which the CHO matches")
endif()

# The longest tests start first (ctest starts a higher COST first, and a clean build has no
# timings of its own yet), so that the two cores finish together. Seconds on 2 cores.
foreach(entry "cli.cluster.references 60"
              "cli.cluster.resume_after_stops_at_several_moments 45"
              "cli.search_task_runs_on_the_default_scene 37"
              "cli.reliability.force_over_a_complete_study_leaves_old_or_new 35"
              "cli.estimation_task_runs_on_the_default_scene 34"
              "cli.cluster.example_shards_locally_merge_to_one_run 30"
              "cli.collection.reads_nifti_npy_and_dicom 29"
              "cli.cluster.mpi_stop_and_resume_on_other_ranks 25"
              "cli.cluster.mpi_killed_rank_ends_the_job_and_the_study_resumes 22"
              "cli.reader_study.modes 22"
              "cli.collection.damaged_members_are_errors_never_crashes 20"
              "cli.cluster.damaged_shard_files_are_refused 10"
              "cli.cluster.bad_shard_sets_are_refused 10")
  string(REPLACE " " ";" entry "${entry}")
  list(GET entry 0 name)
  list(GET entry 1 seconds)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${seconds})
  endif()
endforeach()
