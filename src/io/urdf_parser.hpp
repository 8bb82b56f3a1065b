#pragma once
/// @file
/// The URDF parser module (src/io/urdf_parser.cpp, libcontrail_urdf_parser.so),
/// internal. urdfdom and the TinyXML and console_bridge it needs are linked
/// into this module only, which io/urdf.cpp loads on the first URDF it reads,
/// so that a command without a robot does not map them at start (bench/
/// RESULTS.md, session 15). The module parses; io/urdf.cpp checks and walks the
/// result (urdfdom's model is plain data, read through its headers).

#include <urdf_model/model.h>
#include <urdf_world/types.h>

#include <string>
#include <vector>

namespace contrail::detail {

/// A named <link> or <joint> child of <robot>, in file order.
struct UrdfElement {
  bool joint = false;
  std::string name;
  int line = 0;
  bool has_child = false;  ///< a joint with a <child link=...>
  std::string child;       ///< that link
  bool mimic = false;      ///< a joint with a <mimic> element
};

/// What the module reads of a URDF text.
struct UrdfParse {
  int xml_error_line = 0;
  std::string xml_error;  ///< TinyXML's description; empty when the XML is well formed
  bool robot = false;     ///< the document has a <robot> element
  std::vector<UrdfElement> elements;
  /// urdfdom's model, read only when the XML is well formed and has a
  /// <robot>; null when urdfdom refused it, `message` then says why (its first
  /// warning or error, or its exception).
  urdf::ModelInterfaceSharedPtr model;
  std::string message;
};

/// The module's entry point, `contrail_urdf_parse` (C linkage, so that its name
/// is not mangled): fills `out` for the text `xml`. Thread-safe.
using UrdfParseFunction = void (*)(const std::string& xml, UrdfParse& out);

}  // namespace contrail::detail
