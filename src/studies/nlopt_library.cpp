#include "studies/nlopt_library.hpp"

#include <string>

#include "core/shared_library.hpp"

namespace contrail::detail {

const NloptLibrary* nlopt_library(const char** why) {
  // The library's soname first (LD_LIBRARY_PATH is honoured), then its full
  // path found at configure time.
  static const LoadedLibrary<NloptLibrary> loaded =
      load_library<NloptLibrary>({CONTRAIL_NLOPT_SONAME, CONTRAIL_NLOPT_PATH}, false,
                                 "NLopt (" CONTRAIL_NLOPT_SONAME ")", [](void* handle, NloptLibrary& f) -> const char* {
#define CONTRAIL_NLOPT_FUNCTION(name) \
  if (!(f.name = shared_symbol_as<decltype(&::name)>(handle, #name))) return #name;
#include "studies/nlopt_functions.inc"
#undef CONTRAIL_NLOPT_FUNCTION
                                   return nullptr;
                                 });
  return loaded_functions(loaded, why);
}

}  // namespace contrail::detail
