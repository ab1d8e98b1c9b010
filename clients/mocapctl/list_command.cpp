// `mocapctl list [--json]`: the clips the server offers (LIST_CLIPS), with each loop's source
// window (SPEC.md 5.5; a version 1 server sends none).

#include <string>

#include "command.hpp"
#include "json_text.hpp"

namespace mocap::ctl {

namespace {

std::string clip_json(const protocol::ClipInfo& clip) {
  const auto& loop = clip.loop;
  return "{\"name\": " + json_quote(clip.name) +
         ", \"duration_s\": " + format_double(clip.duration_s) +
         ", \"fps\": " + format_double(clip.fps) +
         ", \"frame_count\": " + std::to_string(clip.frame_count) +
         ", \"has_loop\": " + (loop.has_loop ? "true" : "false") +
         ", \"loop_period_s\": " + format_double(loop.period_s) + ", \"loop_stride\": [" +
         format_double(loop.stride[0]) + ", " + format_double(loop.stride[1]) + ", " +
         format_double(loop.stride[2]) +
         "], \"loop_yaw_per_cycle_rad\": " + format_double(loop.yaw_per_cycle_rad) +
         ", \"loop_first_frame\": " + std::to_string(loop.first_frame) +
         ", \"loop_last_frame\": " + std::to_string(loop.last_frame) +
         ", \"loop_transition_s\": " + format_double(loop.transition_s) +
         ", \"fit_rms_error\": " + format_double(clip.fit_rms_error) +
         ", \"fit_max_error\": " + format_double(clip.fit_max_error) + "}";
}

// "frames 3..87" or "frames 40..220 + 1 s transition"; empty when the server sent no window.
std::string loop_window_text(const protocol::LoopInfo& loop) {
  if (loop.last_frame <= loop.first_frame) return "";
  std::string text =
      ", frames " + std::to_string(loop.first_frame) + ".." + std::to_string(loop.last_frame);
  if (loop.transition_s > 0.0)
    text += " + " + format_double(loop.transition_s) + " s synthesised transition";
  return text;
}

std::string clip_line(const protocol::ClipInfo& clip) {
  std::string line = clip.name + "  " + format_double(clip.duration_s) + " s  " +
                     std::to_string(clip.frame_count) + " frames at " + format_double(clip.fps) +
                     " fps  fit rms " + format_double(clip.fit_rms_error) + " max " +
                     format_double(clip.fit_max_error);
  if (clip.loop.has_loop)
    line += "  loop " + format_double(clip.loop.period_s) + " s, stride [" +
            format_double(clip.loop.stride[0]) + ", " + format_double(clip.loop.stride[1]) + ", " +
            format_double(clip.loop.stride[2]) + "], yaw " +
            format_double(clip.loop.yaw_per_cycle_rad) + " rad/cycle" + loop_window_text(clip.loop);
  else
    line += "  no loop";
  return line;
}

std::string render_clips(client::Client& client, bool json) {
  const auto clips = client.list_clips();
  std::string out;
  if (json) {
    out = "[";
    for (std::size_t i = 0; i < clips.size(); ++i) out += (i ? ", " : "") + clip_json(clips[i]);
    out += "]\n";
  } else {
    for (const auto& clip : clips) out += clip_line(clip) + '\n';
  }
  return out;
}

}  // namespace

Command add_list_command(CLI::App& parent, const GlobalOptions& global) {
  return add_text_or_json_command(parent, global, "list", "List the server's clips (LIST_CLIPS)",
                                  "Print a JSON array of clips", render_clips);
}

}  // namespace mocap::ctl
