# End-to-end tests of the instamap executable: exit codes and messages.
set(CLI $<TARGET_FILE:instamap_cli>)
set(W ${CMAKE_CURRENT_BINARY_DIR}/work)

# cli_test(<name> EXIT <code|nonzero> [STDOUT re] [STDERR re] [LABELS l] [FIXTURES f] CMD args...)
function(cli_test name)
  cmake_parse_arguments(T "" "EXIT;STDOUT;STDERR;LABELS;SETUP" "CMD;FIXTURES" ${ARGN})
  set(defs -DEXPECT_EXIT=${T_EXIT})
  if(DEFINED T_STDOUT)
    list(APPEND defs "-DEXPECT_STDOUT=${T_STDOUT}")
  endif()
  if(DEFINED T_STDERR)
    list(APPEND defs "-DEXPECT_STDERR=${T_STDERR}" -DONE_LINE_STDERR=ON)
  endif()
  string(REPLACE ";" "|" cmd "${CLI};${T_CMD}")
  add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" ${defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  set_tests_properties(cli.${name} PROPERTIES LABELS "${T_LABELS}")
  # Every CLI test starts from an empty work folder (commands refuse to write
  # over earlier outputs, so a second ctest run must not find the first's).
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED "cli_clean;${T_FIXTURES}")
  if(T_SETUP)
    set_tests_properties(cli.${name} PROPERTIES FIXTURES_SETUP ${T_SETUP})
  endif()
endfunction()

add_test(NAME cli.clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${W})
set_tests_properties(cli.clean PROPERTIES FIXTURES_SETUP cli_clean LABELS unit)

cli_test(no_command EXIT 2 STDOUT "" CMD)
cli_test(help EXIT 0 STDOUT "commands:.*synth.*eval" CMD --help)
cli_test(unknown_command EXIT 2 STDERR "unknown command 'frobnicate'" CMD frobnicate)
foreach(c synth demo "eval;ate" "eval;rpe")
  string(REPLACE ";" "_" n "${c}")
  cli_test(help_${n} EXIT 0 STDOUT "usage: instamap" CMD ${c} --help)
endforeach()
cli_test(unknown_option EXIT 2 STDERR "unknown option --bogus" CMD synth ${W}/x --bogus)
cli_test(bad_number EXIT 2 STDERR "--frames: 'ten' is not a finite number" CMD synth ${W}/x --frames ten)
cli_test(bad_noise EXIT 2 STDERR "--noise: expected kinect or none" CMD synth ${W}/x --noise loud)

cli_test(synth_small EXIT 0 STDOUT "frames 5" SETUP synth CMD synth ${W}/seq --frames 5 --width 96 --height 72)
cli_test(ate_self EXIT 0 STDOUT "ATE RMSE: 0.000000 m \\(5 pairs\\)" FIXTURES synth
         CMD eval ate ${W}/seq/groundtruth.txt ${W}/seq/groundtruth.txt --json ${W}/ate.json --plot ${W}/ate.png)
cli_test(rpe_self EXIT 0 STDOUT "RPE translation RMSE: 0.000000 m" FIXTURES synth
         CMD eval rpe ${W}/seq/groundtruth.txt ${W}/seq/groundtruth.txt --delta 1 --delta-unit frames)
cli_test(ate_missing_file EXIT 1 STDERR "nothere.txt: file not found" FIXTURES synth
         CMD eval ate ${W}/seq/groundtruth.txt ${W}/nothere.txt)
cli_test(ate_bad_line EXIT 1 STDERR "rgb.txt:4: expected 8 columns" FIXTURES synth
         CMD eval ate ${W}/seq/groundtruth.txt ${W}/seq/rgb.txt)
cli_test(ate_time_mismatch EXIT 1 STDERR "at least 3 are needed" FIXTURES synth
         CMD eval ate ${W}/seq/groundtruth.txt ${W}/seq/groundtruth.txt --offset 100)
cli_test(demo_small EXIT 0 STDOUT "ATE RMSE +0\\.0[0-9]+ m \\(12 pairs\\)" CMD demo --work ${W}/demo --frames 12)
# The scalar reference kernels (util/simd.hpp): CI runs them as well as the dispatched SIMD ones.
cli_test(demo_scalar_kernels EXIT 0 STDOUT "ATE RMSE +0\\.0[0-9]+ m \\(12 pairs\\)" CMD demo --work ${W}/demo_scalar --frames 12)
set_tests_properties(cli.demo_scalar_kernels PROPERTIES ENVIRONMENT INSTAMAP_SIMD=scalar)
cli_test(simd_unknown_target EXIT 1 STDERR "INSTAMAP_SIMD=bogus: unknown; use auto, scalar or one of" CMD demo --work ${W}/demo_bogus --frames 3)
set_tests_properties(cli.simd_unknown_target PROPERTIES ENVIRONMENT INSTAMAP_SIMD=bogus)
cli_test(help_run EXIT 0 STDOUT "usage: instamap run" CMD run --help)
# Loop closure (issue 12): the demo reports both trajectories; a closed synthetic loop with a
# miscalibrated camera.txt; --no-loop-closure.
cli_test(demo_reports_final_trajectory EXIT 0 STDOUT "ATE RMSE after loops +0\\.0[0-9]+ m \\(trajectory_final.txt, after 0 loop closures\\)"
         CMD demo --work ${W}/demo_final --frames 12)
cli_test(synth_loop EXIT 0 STDOUT "path loop" SETUP synth_loop
         CMD synth ${W}/loopseq --path loop --frames 6 --width 96 --height 72 --calibration-error 0.02)
cli_test(synth_bad_path EXIT 2 STDERR "--path: expected orbit, loop or room, got 'spiral'" CMD synth ${W}/x --path spiral)
cli_test(synth_bad_calibration EXIT 2 STDERR "--calibration-error: must be in \\[-0.5, 0.5\\]" CMD synth ${W}/x --calibration-error 2)
cli_test(synth_bad_colour_scale EXIT 2 STDERR "--colour-focal-scale: must be in \\[0.5, 2\\]" CMD synth ${W}/x --colour-focal-scale 3)
cli_test(synth_bad_colour_baseline EXIT 2 STDERR "--colour-baseline: must be in \\[-0.2, 0.2\\] metres" CMD synth ${W}/x --colour-baseline 1)
cli_test(run_no_loop_closure EXIT 0 STDOUT "frames 6" FIXTURES synth_loop SETUP run_noloop
         CMD run ${W}/loopseq --out ${W}/noloop --no-loop-closure --detections none)
cli_test(run_print_config EXIT 0 STDOUT "\"tracker\": \\{" CMD run --print-config)
cli_test(run_describe_config EXIT 0 STDOUT "tracker.icp_max_distance" CMD run --describe-config)
cli_test(run_small EXIT 0 STDOUT "frames 5 \\(lost 0\\)" FIXTURES synth SETUP ran
         CMD run ${W}/seq --out ${W}/run --threads 2)
cli_test(help_view EXIT 0 STDOUT "usage: instamap view" CMD view --help)
cli_test(view_missing EXIT 1 STDERR "nothere: run folder not found" CMD view ${W}/nothere)
cli_test(view_bad_budget EXIT 2 STDERR "--max-points must be at least 1" CMD view ${W}/run --max-points 0)
cli_test(view_small EXIT 0 STDOUT "wrote .*view.html: [0-9]+ of [0-9]+ points, [0-9]+ instances" FIXTURES ran
         CMD view ${W}/run --out ${W}/view.html)
cli_test(view_keeps_other_files EXIT 1 STDERR "trajectory.txt: exists and is not a page instamap wrote" FIXTURES ran
         CMD view ${W}/run --out ${W}/run/trajectory.txt)
cli_test(view_a_sequence EXIT 1 STDERR "seq: holds an instamap 'sequence' output, not a 'run' output" FIXTURES synth
         CMD view ${W}/seq --out ${W}/seqview.html)
cli_test(view_no_map EXIT 1 STDERR "rgb/map.ply: file not found" FIXTURES synth CMD view ${W}/seq/rgb --out ${W}/rgbview.html)
cli_test(run_ate EXIT 0 STDOUT "ATE RMSE: 0\\.00[0-9]+ m \\(5 pairs\\)" FIXTURES ran
         CMD eval ate ${W}/seq/groundtruth.txt ${W}/run/trajectory.txt)
cli_test(run_missing_sequence EXIT 1 STDERR "nowhere: sequence folder not found" CMD run ${W}/nowhere --out ${W}/x)
cli_test(run_no_out EXIT 2 STDERR "missing --out" FIXTURES synth CMD run ${W}/seq)
cli_test(run_bad_intrinsics EXIT 1 STDERR "--intrinsics: bad intrinsics" FIXTURES synth
         CMD run ${W}/seq --out ${W}/x --intrinsics 0,1,2,3)
cli_test(run_bad_weight EXIT 2 STDERR "--rgb-weight: expected const:VALUE, predictions, learned or learned:FILE" FIXTURES synth
         CMD run ${W}/seq --out ${W}/x --rgb-weight guessed)
cli_test(run_bad_config EXIT 1 STDERR "nothere.json: file not found" CMD run --print-config --config ${W}/nothere.json)

set(D ${INSTAMAP_DATA_DIR}/tum_groundtruth_only)
cli_test(ate_tum_reference EXIT 0 LABELS realdata STDOUT "ATE RMSE: 0.013473 m \\(786 pairs\\)"
         CMD eval ate ${D}/rgbd_dataset_freiburg1_xyz/groundtruth.txt ${D}/rgbd_dataset_freiburg1_xyz/evo_example_rgbdslam_drift_estimate.txt)
cli_test(rpe_tum EXIT 0 LABELS realdata STDOUT "RPE translation RMSE: [0-9.]+ m, rotation RMSE: [0-9.]+ deg"
         CMD eval rpe ${D}/rgbd_dataset_freiburg2_desk/groundtruth.txt ${D}/rgbd_dataset_freiburg2_desk/evo_example_ORB_estimate.txt)

# Semantic mapping: a 60-frame 160x120 sequence with simulated predictions.
cli_test(synth_sem EXIT 0 STDOUT "frames 60" SETUP synth_sem CMD synth ${W}/sem --frames 60 --width 160 --height 120)
cli_test(run_sem EXIT 0 STDOUT "instances [1-9][0-9]* output" FIXTURES synth_sem SETUP ran_sem
         CMD run ${W}/sem --out ${W}/run_sem --threads 2)
cli_test(eval_iou EXIT 0 STDOUT "mean IoU single-frame: 0\\.[0-9]+  map: 0\\.[0-9]+  \\([1-9] objects, 60 frames\\)"
         FIXTURES ran_sem CMD eval iou ${W}/sem ${W}/run_sem --json ${W}/iou.json)
cli_test(eval_recon EXIT 0 STDOUT "mean reconstruction error: [0-9.]+ mm \\([1-9] objects"
         FIXTURES ran_sem CMD eval recon ${W}/run_sem ${W}/sem/models --gt-trajectory ${W}/sem/groundtruth.txt)
cli_test(eval_recon_no_gt EXIT 2 STDERR "missing --gt-trajectory" FIXTURES ran_sem CMD eval recon ${W}/run_sem ${W}/sem/models)
cli_test(eval_recon_no_models EXIT 1 STDERR "nomodels: models folder not found" FIXTURES ran_sem
         CMD eval recon ${W}/run_sem ${W}/nomodels --gt-trajectory ${W}/sem/groundtruth.txt)
cli_test(run_sem_simulated EXIT 0 STDOUT "instances [1-9][0-9]* output" FIXTURES synth_sem
         CMD run ${W}/sem --out ${W}/run_sim --detections simulated --no-refine --no-masks --threads 2)
cli_test(eval_iou_no_masks EXIT 1 STDERR "no reprojected masks" FIXTURES synth_sem
         CMD eval iou ${W}/sem ${W}/nothing)
cli_test(run_bad_detections EXIT 2 STDERR "--detections: expected predictions, simulated or none" FIXTURES synth_sem
         CMD run ${W}/sem --out ${W}/x --detections maybe)
# Predictions of another image size: fatal with --strict, skipped and counted without.
cli_test(run_predictions_wrong_size_strict EXIT 1 STDERR "_0.png: mask is 96x72 but the frame is 160x120"
         FIXTURES synth synth_sem CMD run ${W}/sem --out ${W}/x --predictions ${W}/seq/predictions --strict --frames 3 --quiet)
cli_test(run_predictions_wrong_size_lenient EXIT 0 STDOUT "frames with skipped detections [1-3]"
         FIXTURES synth synth_sem CMD run ${W}/sem --out ${W}/x2 --predictions ${W}/seq/predictions --frames 3 --no-masks)
foreach(c "eval;iou" "eval;recon")
  string(REPLACE ";" "_" n "${c}")
  cli_test(help_${n} EXIT 0 STDOUT "usage: instamap" CMD ${c} --help)
endforeach()

# The Mask R-CNN exporter (python3-torchvision), untrained, read back strictly.
# Debian's python3 (where apt puts torchvision), not whichever is first in PATH.
find_program(INSTAMAP_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME cli.export_maskrcnn
         COMMAND ${CMAKE_COMMAND} -DPYTHON=${INSTAMAP_PYTHON} -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/export_maskrcnn.py
                 -DCLI=${CLI} -DWORK=${W}/exporter -P ${CMAKE_CURRENT_SOURCE_DIR}/run_exporter.cmake)
set_tests_properties(cli.export_maskrcnn PROPERTIES LABELS "unit;python" TIMEOUT 300 FIXTURES_REQUIRED cli_clean)

# The learned photometric weight: train on a small sequence with hard stretches, then map with it.
cli_test(synth_hard EXIT 0 STDOUT "frames 100" SETUP synth_hard
         CMD synth ${W}/hard --frames 100 --width 160 --height 120 --seed 3 --stretches exposure,blur,low-texture)
cli_test(train_weight EXIT 0 STDOUT "class balance: [0-9]+ of 99 frames.*cross-validation: accuracy 0\\.[0-9]+, ROC AUC"
         FIXTURES synth_hard SETUP trained CMD train-weight ${W}/hard --out ${W}/weight.json --folds 3 --quiet)
cli_test(run_learned EXIT 0 STDOUT "frames 100 \\(lost 0\\)" FIXTURES synth_hard trained
         CMD run ${W}/hard --out ${W}/run_learned --rgb-weight learned:${W}/weight.json --detections none --threads 2)
cli_test(run_learned_default EXIT 0 STDOUT "frames 5 \\(lost 0\\)" FIXTURES synth
         CMD run ${W}/seq --out ${W}/run_learned_default --rgb-weight learned --detections none --threads 2)
cli_test(run_learned_missing EXIT 1 STDERR "nothere.json: file not found" FIXTURES synth
         CMD run ${W}/seq --out ${W}/x --rgb-weight learned:${W}/nothere.json)
cli_test(train_weight_one_class EXIT 1 STDERR "training needs both" FIXTURES synth
         CMD train-weight ${W}/seq --out ${W}/x.json --quiet --max-translation 100 --max-rotation 100)
cli_test(train_weight_no_out EXIT 2 STDERR "missing --out" FIXTURES synth CMD train-weight ${W}/seq)
cli_test(synth_bad_stretch EXIT 2 STDERR "--stretches: expected exposure, blur or low-texture, got 'fog'"
         CMD synth ${W}/x --stretches blur,fog)
cli_test(help_train_weight EXIT 0 STDOUT "usage: instamap train-weight SEQUENCE\\.\\.\\." CMD train-weight --help)

# Data safety end to end (issue 9): output-folder policy, full disk, bounds, messages.
add_test(NAME cli.data_safety COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/data_safety_test.sh ${CLI} ${W}/safety)
set_tests_properties(cli.data_safety PROPERTIES LABELS unit TIMEOUT 600 FIXTURES_REQUIRED cli_clean)
# Without loop closure the final trajectory is the online one, byte for byte.
add_test(NAME cli.no_loop_closure_final_is_online
         COMMAND ${CMAKE_COMMAND} -E compare_files ${W}/noloop/trajectory.txt ${W}/noloop/trajectory_final.txt)
set_tests_properties(cli.no_loop_closure_final_is_online PROPERTIES LABELS unit FIXTURES_REQUIRED "cli_clean;run_noloop")
