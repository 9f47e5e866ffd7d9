#include "inspect_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "posetree/core/process_stats.h"
#include "posetree/format/index_contents.h"

namespace posetree {
namespace {

int inspect(const std::string& path, bool json) {
  Result<MappedIndex> index = MappedIndex::open(path, false);
  if (!index) return std::fprintf(stderr, "error: %s\n", index.error().message.c_str()), 1;
  const MappedIndex& m = index.value();
  nlohmann::json sections = nlohmann::json::array();
  for (const SectionEntry& s : m.sections()) {
    char crc[16];
    std::snprintf(crc, sizeof crc, "%08x", s.crc);
    sections.push_back({{"type", s.type},
                        {"name", section_name(s.type)},
                        {"offset", s.offset},
                        {"size", s.size},
                        {"crc32", crc}});
  }
  nlohmann::json out = {{"file", path},
                        {"format_version", m.version()},
                        {"file_size", m.file_size()},
                        {"sections", sections}};
  Result<IndexView> view = IndexView::from(m);
  if (view) {
    const IndexView& v = view.value();
    out["frames"] = v.frame_count();
    out["clips"] = v.clips().size();
    out["exemplars"] = v.exemplar_count();
    out["codes"] = v.has_codes();
    out["clip_tags"] = v.clip_tags() ? v.clip_tags()->names.size() : 0;
    out["metadata"] = nlohmann::json::parse(v.metadata_json(), nullptr, false);
  } else {
    out["contents_error"] = view.error().message;
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%s: posetree index, format %u, %llu bytes\n", path.c_str(), m.version(),
                static_cast<unsigned long long>(m.file_size()));
    for (const auto& s : sections) {
      std::printf("  %-15s offset %10llu  size %10llu  crc32 %s\n",
                  s["name"].get<std::string>().c_str(), s["offset"].get<unsigned long long>(),
                  s["size"].get<unsigned long long>(), s["crc32"].get<std::string>().c_str());
    }
    if (view) {
      std::printf("  %lld frames, %zu clips, %lld exemplars%s\n",
                  static_cast<long long>(view.value().frame_count()), view.value().clips().size(),
                  static_cast<long long>(view.value().exemplar_count()),
                  view.value().has_codes() ? ", codes" : "");
      if (const ClipTagsView* tags = view.value().clip_tags())
        std::printf("  %zu clip tags\n", tags->names.size());
      std::printf("  metadata %s\n", std::string(view.value().metadata_json()).c_str());
    } else {
      std::printf("  contents: %s\n", view.error().message.c_str());
    }
  }
  return view ? 0 : 1;
}

int verify(const std::string& path) {
  const Stopwatch clock;
  Result<MappedIndex> index = MappedIndex::open(path, true);
  if (!index)
    return std::printf("%s: INVALID: %s\n", path.c_str(), index.error().message.c_str()), 1;
  Result<IndexView> view = IndexView::from(index.value());
  if (!view) return std::printf("%s: INVALID: %s\n", path.c_str(), view.error().message.c_str()), 1;
  std::printf("%s: ok (every checksum and count checked in %.3f s)\n", path.c_str(),
              clock.seconds());
  return 0;
}

}  // namespace

void add_inspect_commands(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* ins =
      app.add_subcommand("inspect", "Header, sections, counts and parameters of an index");
  ins->add_option("index", *path, "The .ptree file")->required();
  ins->add_flag("--json", *json, "Print as JSON");
  ins->callback([path, json, &exit_code]() { exit_code = inspect(*path, *json); });
  auto vpath = std::make_shared<std::string>();
  CLI::App* ver =
      app.add_subcommand("verify", "Deep check of an index; the exit code is the verdict");
  ver->add_option("index", *vpath, "The .ptree file")->required();
  ver->callback([vpath, &exit_code]() { exit_code = verify(*vpath); });
}

}  // namespace posetree
