# cmake -DFASTDDSGEN=... -DGEN_DIR=... -DINCLUDE_DIR=... -DLIST_FILE=files.txt -DLOG=... -P RunFastddsgen.cmake
# One fastddsgen invocation for every file (one JVM start), then a check that every declared
# output is complete: fastddsgen 2.3 has been seen to leave an included type's files empty or
# missing (most likely the shared-tmpdir race below, which is now avoided; the check stays). Files that fail the check are generated again,
# one by one; the build fails if they are still incomplete.
# fastddsgen writes intermediate files under java.io.tmpdir (/tmp) by name, so two builds
# generating at the same time (two build trees, two users) overwrite each other's output: one
# tree then gets the other's files (seen with several build trees on one machine). Each build
# tree gets its own temporary folder.
set(_java_tmp ${GEN_DIR}/.fastddsgen-tmp)
file(MAKE_DIRECTORY ${_java_tmp})
set(ENV{JAVA_TOOL_OPTIONS} "$ENV{JAVA_TOOL_OPTIONS} -Djava.io.tmpdir=${_java_tmp}")

function(run_gen files)
  execute_process(COMMAND ${FASTDDSGEN} -replace -typeros2 -cs -d ${GEN_DIR} -I ${INCLUDE_DIR} ${files}
                  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
  file(APPEND ${LOG} "${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fastddsgen failed (${rc}); see ${LOG}\n${err}")
  endif()
endfunction()

function(incomplete out_var)
  set(bad "")
  foreach(idl ${FILES})
    get_filename_component(base ${idl} NAME_WE)
    set(ok TRUE)
    foreach(pair "${base}.h|class ${base}" "${base}PubSubTypes.h|class ${base}PubSubType"
                 "${base}.cxx|${base}" "${base}PubSubTypes.cxx|${base}PubSubType")
      string(REPLACE "|" ";" pair "${pair}")
      list(GET pair 0 f)
      list(GET pair 1 needle)
      if(NOT EXISTS ${GEN_DIR}/${f})
        set(ok FALSE)
      else()
        file(STRINGS ${GEN_DIR}/${f} hits REGEX "${needle}" LIMIT_COUNT 1)
        if(NOT hits)
          set(ok FALSE)
        endif()
      endif()
    endforeach()
    if(NOT ok)
      list(APPEND bad ${idl})
    endif()
  endforeach()
  set(${out_var} "${bad}" PARENT_SCOPE)
endfunction()

file(READ ${LIST_FILE} FILES)
file(WRITE ${LOG} "")
file(MAKE_DIRECTORY ${GEN_DIR})
run_gen("${FILES}")
incomplete(bad)
foreach(attempt 1 2)
  if(NOT bad)
    break()
  endif()
  file(APPEND ${LOG} "\nregenerating incomplete outputs: ${bad}\n")
  foreach(idl ${bad})
    run_gen("${idl}")
  endforeach()
  incomplete(bad)
endforeach()
if(bad)
  message(FATAL_ERROR "fastddsgen left incomplete outputs for: ${bad} (see ${LOG})")
endif()
