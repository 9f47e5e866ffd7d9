// posetree poses and clip: joint positions of frames and of clip ranges.
#include <cstdio>

#include "cli_common.h"
#include "posetree/core/skeleton16.h"

namespace posetree::cli {
namespace {

int run_poses(Client& client, const Common& common, const std::vector<std::string>& texts) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  std::vector<pr::FrameRef> frames;
  if (!parse_frame_refs(texts, clips, frames)) return 1;
  const Reply reply = client.poses(frames);
  if (!reply.ok()) return report_failure(reply);
  const auto* positions = reply.body<pr::PosesResponse>()->positions();
  json out = json::array();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    json joints = json::object();
    for (int j = 0; j < posetree::kJointCount; ++j) {
      const std::size_t at = i * posetree::kPoseFloats + 3 * j;
      joints[std::string(posetree::kJointNames[j])] = {positions->Get(at), positions->Get(at + 1),
                                                       positions->Get(at + 2)};
    }
    out.push_back(
        {{"clip", clips.name(frames[i].clip())}, {"frame", frames[i].frame()}, {"joints", joints}});
  }
  if (common.json) {
    print(out);
    return 0;
  }
  for (const json& p : out) {
    std::printf("%s:%d\n", p["clip"].get<std::string>().c_str(), p["frame"].get<int>());
    for (const auto& [name, xyz] : p["joints"].items())
      std::printf("  %-10s % .3f % .3f % .3f\n", name.c_str(), xyz[0].get<double>(),
                  xyz[1].get<double>(), xyz[2].get<double>());
  }
  return 0;
}

int run_clip(Client& client, const Common& common, const std::string& name, unsigned start,
             unsigned count) {
  ClipTable clips;
  int code = 0;
  if (!load_clips(client, clips, code)) return code;
  const long clip = clips.find(name);
  if (clip < 0) {
    std::fprintf(stderr, "posetree: no clip '%s' in this index\n", name.c_str());
    return 1;
  }
  const Reply reply = client.clip(static_cast<std::uint32_t>(clip), start, count);
  if (!reply.ok()) return report_failure(reply);
  const auto* r = reply.body<pr::ClipResponse>();
  const std::size_t frames = r->positions()->size() / posetree::kPoseFloats;
  if (common.json) {
    print({{"clip", clips.name(r->clip())},
           {"start", r->start()},
           {"fps", r->fps()},
           {"frames", frames},
           {"positions", std::vector<float>(r->positions()->begin(), r->positions()->end())}});
    return 0;
  }
  std::printf("%s: frames %u..%zu at %g fps (%zu poses of 16 joints; --json gives them)\n",
              clips.name(r->clip()).c_str(), r->start(), r->start() + frames, r->fps(), frames);
  return 0;
}

}  // namespace

void add_frame_commands(CLI::App& app, const Common& common, int& exit_code) {
  auto* poses = app.add_subcommand("poses", "Joint positions of frames");
  static std::vector<std::string> pose_frames;
  poses->add_option("frames", pose_frames, "CLIP:FRAME ...")->required();
  poses->callback([&] { exit_code = run_poses(*connect(common), common, pose_frames); });

  auto* clip = app.add_subcommand("clip", "The frames of a clip range");
  static std::string clip_name;
  static unsigned clip_start = 0, clip_count = 0xFFFFFFFFu;
  clip->add_option("clip", clip_name, "Clip name or index")->required();
  clip->add_option("--start", clip_start, "First frame");
  clip->add_option("--count", clip_count, "Frames");
  clip->callback(
      [&] { exit_code = run_clip(*connect(common), common, clip_name, clip_start, clip_count); });
}

}  // namespace posetree::cli
