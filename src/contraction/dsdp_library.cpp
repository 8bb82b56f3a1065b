#include "contraction/dsdp_library.hpp"

#include <string>

#include "core/shared_library.hpp"

namespace contrail::detail {

const DsdpLibrary* dsdp_library(const char** why) {
  // The library's soname first (LD_LIBRARY_PATH is honoured), then its full
  // path found at configure time.
  static const LoadedLibrary<DsdpLibrary> loaded =
      load_library<DsdpLibrary>({CONTRAIL_DSDP_SONAME, CONTRAIL_DSDP_PATH}, false, "DSDP (" CONTRAIL_DSDP_SONAME ")",
                                [](void* handle, DsdpLibrary& f) -> const char* {
#define CONTRAIL_DSDP_FUNCTION(name) \
  if (!(f.name = shared_symbol_as<decltype(&::name)>(handle, #name))) return #name;
#include "contraction/dsdp_functions.inc"
#undef CONTRAIL_DSDP_FUNCTION
                                  return nullptr;
                                });
  return loaded_functions(loaded, why);
}

}  // namespace contrail::detail
