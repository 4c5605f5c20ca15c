# Fails if an image's symbol table holds something a heap-free, exception-free,
# I/O-free, single-precision image must not link:
#   malloc free _sbrk (and newlib's reentrant _malloc_r _free_r), operator new
#   and delete, __cxa_allocate_exception __cxa_throw (and the guard and
#   personality routines that come with them), stdio and the semihosting
#   layer (printf puts fwrite _write initialise_monitor_handles), and, with
#   FORBID_DOUBLE, double-precision soft-float helpers (__aeabi_d*, the
#   conversions to double __aeabi_*2d, and libgcc's *df* routines), and,
#   with FORBID_PIL, code of the processor in the loop or of the simulator
#   (anything in tendon::pil or tendon::sim, the link's frames included),
#   in the symbol table and, with MAP, in the memory map of the linker's map
#   file (mangled: 6tendon3pil, 6tendon3sim).
#   cmake -DNM=arm-none-eabi-nm -DELF=fw_control.elf [-DFORBID_DOUBLE=ON]
#         [-DFORBID_PIL=ON [-DMAP=fw_control.map]] -P check_symbols.cmake
# With -DEXPECT_FORBIDDEN=sym1|sym2 the check is turned round (for an image
# built to break the rules): it passes only if each of those symbols is
# found and reported; an entry `map` asks for a finding in the map file.
execute_process(COMMAND ${NM} -C ${ELF} RESULT_VARIABLE rc OUTPUT_VARIABLE symbols ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${ELF}: ${err}")
endif()
string(REGEX MATCHALL "[^\n]+" lines "${symbols}")
list(LENGTH lines count)
if(count LESS 10)
  message(FATAL_ERROR "${ELF}: only ${count} symbols; is it stripped?")
endif()

set(patterns
  " (_?_?malloc|_malloc_r|free|_free_r|calloc|realloc|_sbrk|_sbrk_r)$"
  " operator new"
  " operator delete"
  " __cxa_allocate_exception$"
  " __cxa_throw$"
  " __cxa_guard_acquire$"
  " __gxx_personality_v0$"
  " (printf|iprintf|puts|fputs|fwrite|_write|_write_r|_vfprintf_r|initialise_monitor_handles)$")
if(FORBID_DOUBLE)
  list(APPEND patterns " __aeabi_d[a-z0-9]+$" " __aeabi_[a-z0-9]+2d$" " __[a-z]+df[0-9a-z]*$")
endif()
if(FORBID_PIL)
  list(APPEND patterns "tendon::(pil|sim)::")
endif()

set(found "")
foreach(line IN LISTS lines)
  foreach(p IN LISTS patterns)
    if(line MATCHES "${p}")
      string(APPEND found "\n  ${line}")
    endif()
  endforeach()
endforeach()
set(map_found "")
if(FORBID_PIL AND DEFINED MAP)
  file(READ ${MAP} map_text)
  # The memory map only: the list of discarded input sections comes before it.
  string(FIND "${map_text}" "Linker script and memory map" at)
  if(at LESS 0)
    message(FATAL_ERROR "${MAP}: no memory map; is it a GNU ld map file?")
  endif()
  string(SUBSTRING "${map_text}" ${at} -1 map_text)
  string(REGEX MATCHALL "[^ \n]*6tendon3(pil|sim)[^ \n]*" map_hits "${map_text}")
  list(REMOVE_DUPLICATES map_hits)
  foreach(hit IN LISTS map_hits)
    string(APPEND map_found "\n  map file: ${hit}")
  endforeach()
  string(APPEND found "${map_found}")
endif()
if(DEFINED EXPECT_FORBIDDEN)
  string(REPLACE "|" ";" expected "${EXPECT_FORBIDDEN}")
  foreach(sym IN LISTS expected)
    if(sym STREQUAL "map")
      if(NOT map_found)
        message(FATAL_ERROR "${ELF}: the check found nothing in the map file ${MAP}")
      endif()
    elseif(NOT found MATCHES " ${sym}\n| ${sym}$")
      message(FATAL_ERROR "${ELF}: the check did not report ${sym}; it reported:${found}")
    endif()
  endforeach()
  message(STATUS "${ELF}: the check reports, as it must:${found}")
  return()
endif()
if(found)
  message(FATAL_ERROR "${ELF} links forbidden symbols:${found}")
endif()
message(STATUS "${ELF}: ${count} symbols, none forbidden (double helpers ${FORBID_DOUBLE}, PIL and simulator ${FORBID_PIL})")
