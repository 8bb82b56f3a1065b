#pragma once
/// @file
/// DSDP, loaded when the synthesis first needs it (internal to the synthesis
/// layer). The built-in interior-point solver (contraction/small_sdp.hpp) decides
/// nearly every test, so most processes never call DSDP; linking it would make
/// every one of them map it and its LAPACK, BLAS, gfortran and quadmath at start
/// (about 0.5 ms of each `contrail` command, bench/RESULTS.md, session 14).
/// The functions keep DSDP's own names and signatures (dsdp5.h), as members.

extern "C" {
#include <dsdp5.h>
}

namespace contrail::detail {

struct DsdpLibrary {
#define CONTRAIL_DSDP_FUNCTION(name) decltype(&::name) name = nullptr;
#include "contraction/dsdp_functions.inc"
#undef CONTRAIL_DSDP_FUNCTION
};

/// DSDP's functions, loaded on the first call (thread-safe; later calls cost
/// one atomic read). nullptr when the library or one of its functions cannot be
/// loaded; `why` then says what failed, in one line.
const DsdpLibrary* dsdp_library(const char** why);

}  // namespace contrail::detail
