// The URDF parser module (io/urdf_parser.hpp): TinyXML for the elements and
// their lines, urdfdom for the model, its messages collected from
// console_bridge instead of printed.
#include "io/urdf_parser.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <exception>
#include <mutex>

namespace {

/// Collects urdfdom's messages (it reports through console_bridge).
class Collector : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN && first.empty()) first = text;
  }
  std::string first;
};

/// console_bridge's handler is process-wide: one parse at a time.
std::mutex& parse_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

extern "C" [[gnu::visibility("default")]] void contrail_urdf_parse(const std::string& xml,
                                                                   contrail::detail::UrdfParse& out) {
  out = {};
  {
    TiXmlDocument doc;
    doc.Parse(xml.c_str());
    if (doc.Error()) {
      out.xml_error_line = doc.ErrorRow();
      out.xml_error = doc.ErrorDesc();
      return;
    }
    const TiXmlElement* robot = doc.FirstChildElement("robot");
    if (!robot) return;
    out.robot = true;
    for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Value();
      const char* name = e->Attribute("name");
      if ((tag != "link" && tag != "joint") || !name) continue;
      contrail::detail::UrdfElement el;
      el.joint = tag == "joint";
      el.name = name;
      el.line = e->Row();
      if (el.joint) {
        const TiXmlElement* child = e->FirstChildElement("child");
        const char* link = child ? child->Attribute("link") : nullptr;
        el.has_child = link != nullptr;
        if (link) el.child = link;
        el.mimic = e->FirstChildElement("mimic") != nullptr;
      }
      out.elements.push_back(std::move(el));
    }
  }
  std::lock_guard<std::mutex> lock(parse_mutex());
  Collector collector;
  console_bridge::useOutputHandler(&collector);
  try {
    out.model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    collector.first = e.what();
    out.model.reset();
  }
  console_bridge::restorePreviousOutputHandler();
  out.message = collector.first;
}
