# Defines the imported target hlmpc_sumo (libsumo's C++ library, libsumocpp, which Debian's sumo
# package ships without a CMake config) when SUMO is installed, and sets HLMPC_HAVE_SUMO
# accordingly. SUMO is optional: only the co-simulation (hlmpc/sumo/) needs it.
set(HLMPC_HAVE_SUMO OFF)
if(HLMPC_WITH_SUMO)
  find_path(SUMO_INCLUDE_DIR libsumo/libsumo.h)
  find_library(SUMO_CPP_LIBRARY sumocpp)
  find_program(SUMO_NETCONVERT netconvert)
  if(SUMO_INCLUDE_DIR AND SUMO_CPP_LIBRARY AND SUMO_NETCONVERT)
    set(HLMPC_HAVE_SUMO ON)
    add_library(hlmpc_sumo INTERFACE)
    target_include_directories(hlmpc_sumo SYSTEM INTERFACE ${SUMO_INCLUDE_DIR})
    target_link_libraries(hlmpc_sumo INTERFACE hlmpc ${SUMO_CPP_LIBRARY})
    target_compile_definitions(hlmpc_sumo INTERFACE HLMPC_HAVE_SUMO=1)
  endif()
endif()
message(STATUS "hlmpc: SUMO co-simulation ${HLMPC_HAVE_SUMO}")
