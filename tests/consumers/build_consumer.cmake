# Configures, builds and runs one consumer project: -DSOURCE, -DBINARY, and -DACTTOK_DIR or -DPREFIX.
# -DEXTERN_TEMPLATES=ON also checks that only instantiate.cpp and instantiate_part1.cpp compiled the paradigms (the
# explicit-instantiation mode, in two parts): the other objects must reference the registry, the paradigms' entries
# and their tokenizers' fit without defining them; part 0 defines the registry and FAST's fit (FAST is first in the
# list), each part some paradigm's entry.
file(REMOVE_RECURSE ${BINARY})
# Debug: these projects check how acttok is found, built and linked, not its speed, and -O0 compiles fastest (the
# explicit-instantiation check is also strictest there: nothing is inlined away, every member must link).
set(args -S ${SOURCE} -B ${BINARY} -DCMAKE_BUILD_TYPE=Debug)
if(DEFINED ACTTOK_DIR)
  list(APPEND args -DACTTOK_DIR=${ACTTOK_DIR})
endif()
if(DEFINED PREFIX)
  list(APPEND args -DCMAKE_PREFIX_PATH=${PREFIX})
endif()
cmake_host_system_information(RESULT cores QUERY NUMBER_OF_LOGICAL_CORES)  # the instantiation parts side by side
foreach(step IN ITEMS configure build run)
  if(step STREQUAL configure)
    execute_process(COMMAND ${CMAKE_COMMAND} ${args} RESULT_VARIABLE rc)
  elseif(step STREQUAL build)
    execute_process(COMMAND ${CMAKE_COMMAND} --build ${BINARY} --parallel ${cores} RESULT_VARIABLE rc)
  else()
    execute_process(COMMAND ${BINARY}/consumer RESULT_VARIABLE rc)
  endif()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer ${SOURCE}: ${step} failed (${rc})")
  endif()
endforeach()

if(EXTERN_TEMPLATES)
  find_program(NM nm REQUIRED)
  set(objects ${BINARY}/CMakeFiles/consumer.dir)
  set(defined_at "[0-9a-f]+ [TW] [^\n]*")  # an nm line of a symbol the object defines
  string(CONCAT fast_fit_symbol "acttok::tokenizer<acttok::policy::quantile_normalizer<void>, "
         "acttok::policy::fixed_chunker<void>, acttok::policy::dct2<void>, acttok::policy::scale_round<void>, "
         "acttok::policy::bpe<void>, void>::fit\\(")
  foreach(object IN ITEMS main.cpp fit_by_name.cpp paradigms_directly.cpp instantiate.cpp instantiate_part1.cpp)
    execute_process(COMMAND ${NM} -C ${objects}/${object}.o OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "consumer ${SOURCE}: nm ${object}.o failed (${rc})")
    endif()
    string(REGEX MATCH "${defined_at}acttok::(policy::)?any_tokenizer(<void>)?::paradigms<acttok::paradigm_list<"
           registry "${symbols}")
    string(REGEX MATCH "${defined_at}acttok::detail::make_entry<" paradigm "${symbols}")
    string(REGEX MATCH "${defined_at}${fast_fit_symbol}" fast_fit "${symbols}")
    string(REGEX MATCH "${defined_at}acttok::tokenizer<[^\n]*>::fit\\(" any_fit "${symbols}")
    if(object STREQUAL "instantiate.cpp" AND NOT (registry AND fast_fit))
      message(FATAL_ERROR "consumer ${SOURCE}: instantiate.cpp.o (part 0) does not define the paradigm registry "
                          "and FAST's tokenizer")
    elseif(object MATCHES "^instantiate" AND NOT paradigm)
      message(FATAL_ERROR "consumer ${SOURCE}: ${object}.o does not define the entry of any paradigm")
    elseif(NOT object MATCHES "^instantiate" AND (registry OR paradigm OR any_fit))
      message(FATAL_ERROR "consumer ${SOURCE}: ${object}.o compiled the paradigm registry or a tokenizer despite "
                          "ACTTOK_EXTERN_TEMPLATES: ${registry}${paradigm}${any_fit}")
    endif()
  endforeach()
  message(STATUS "consumer ${SOURCE}: only the two instantiation parts compiled the paradigms")
endif()
