// `protocols`: the protocols available, with their step lists.
#include <iomanip>

#include "cli/command.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::cli {

namespace {
struct ProtocolsOptions {
  bool json = false;
  std::string name;
};

int runProtocols(const ProtocolsOptions& o) {
  using namespace core::protocols;
  std::vector<std::string> problems;
  std::vector<Protocol> all = loadAllProtocols(&problems);
  if (!o.name.empty()) {
    auto p = findProtocol(o.name);
    if (!p) return reportError(p.error().message);
    all = {*p};
  }
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& p : all) list.push_back(protocolToJson(p));
    printJson({{"protocols", list}, {"search_path", protocolSearchPath()}, {"problems", problems}});
    return kExitOk;
  }
  for (const auto& p : all) {
    std::cout << p.name << "  -  " << p.title << " (" << p.purpose << ", " << p.device << ", "
              << p.steps.size() << " steps)\n";
    if (o.name.empty()) continue;
    std::cout << "  " << p.description << "\n";
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
      const auto& s = p.steps[i];
      std::cout << "  " << std::setw(2) << i + 1 << ". " << std::left << std::setw(12) << s.id << std::right
                << std::setw(9) << stepKindName(s.kind) << "  bearing " << std::setw(5) << s.dials.bearing_deg
                << "  outer " << std::setw(5) << s.dials.outer_deg << "  inner " << std::setw(5) << s.dials.inner_deg
                << "  " << s.up_axis << " up";
      if (s.kind == StepKind::Static) std::cout << "  hold >= " << s.hold_s << " s";
      if (s.kind == StepKind::Rotation)
        std::cout << "  turn " << core::gimbal::jointName(*s.joint) << " by " << s.angle_deg << " deg";
      std::cout << "\n      " << s.instruction << "\n";
    }
  }
  for (const auto& pr : problems) std::cerr << "warning: " << pr << "\n";
  return kExitOk;
}
}  // namespace

void addProtocols(CLI::App& app) {
  auto o = std::make_shared<ProtocolsOptions>();
  auto* sub = app.add_subcommand("protocols", "List the protocols available, with their step lists");
  sub->add_option("name", o->name, "Show the steps of this protocol only");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runProtocols(*o); });
}

}  // namespace gimballab::cli
