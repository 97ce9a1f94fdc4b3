# The Mask R-CNN exporter, untrained, on two synthetic frames; instamap must
# read its output strictly (any invalid prediction is then an error).
#   -DPYTHON=... -DSCRIPT=... -DCLI=... -DWORK=...
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CLI} synth ${WORK}/seq --frames 2 --width 160 --height 120 RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "synth failed: ${err}")
endif()
execute_process(COMMAND ${PYTHON} ${SCRIPT} ${WORK}/seq --out ${WORK}/pred --random-weights --score-threshold 0
                        --max-detections 4 --min-size 240 --threads 2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exporter failed (exit ${rc}):\n${out}\n${err}")
endif()
if(NOT out MATCHES "2 frames, [1-9][0-9]* detections")
  message(FATAL_ERROR "exporter wrote no detections:\n${out}")
endif()
execute_process(COMMAND ${CLI} run ${WORK}/seq --out ${WORK}/run --predictions ${WORK}/pred --strict --quiet
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "instamap did not accept the exporter's predictions (exit ${rc}):\n${err}")
endif()
file(READ ${WORK}/run/report.json report)
if(NOT report MATCHES "\"frames_with_skipped_detections\": 0" OR NOT report MATCHES "\"detections\": [1-9]")
  message(FATAL_ERROR "report does not show the exporter's detections fused:\n${report}")
endif()
