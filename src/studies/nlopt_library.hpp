#pragma once
/// @file
/// NLopt, loaded when `tune` first needs it (internal to the studies layer).
/// Only the tuner calls it; linking it would make every `contrail` process map
/// it at start (about 0.2 ms each, bench/RESULTS.md, session 15). The tuner
/// calls NLopt's C interface (nlopt.h) through this table, with the same
/// algorithms and settings its C++ wrapper passed on; the functions keep their
/// names and signatures, as members.

#include <nlopt.h>

namespace contrail::detail {

struct NloptLibrary {
#define CONTRAIL_NLOPT_FUNCTION(name) decltype(&::name) name = nullptr;
#include "studies/nlopt_functions.inc"
#undef CONTRAIL_NLOPT_FUNCTION
};

/// NLopt's functions, loaded on the first call (thread-safe; later calls cost
/// one atomic read). nullptr when the library or one of its functions cannot be
/// loaded; `why` then says what failed, in one line.
const NloptLibrary* nlopt_library(const char** why);

}  // namespace contrail::detail
