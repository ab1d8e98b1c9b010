#pragma once
// What `mocap export` and `mocapctl export` share (docs/export.md): the output files an export
// writes, the frame times it samples, and everything after sampling. The exported frames are a
// clip's dof values (AMC layout and units) at those times; they are written as BVH (through the
// local poses DofsToLocalJob makes of them), as ASF + AMC, or as CSV. `mocap export` samples a
// clip it builds, `mocapctl export` asks a running mocapd for the same dof values, so the two
// write the same bytes for the same clip.
//
// Errors are std::invalid_argument. Bad options name the option as both commands spell it
// (--format, --out-asf, --cycles, --seconds, --rate); what cannot be written names the format
// ("cannot write BVH: ...") and the caller adds the source it came from.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/clip_sampler.hpp"

namespace mocap::motion {

enum class ExportFormat : std::uint8_t { bvh, amc, csv };

const char* export_format_name(ExportFormat format) noexcept;  // "bvh", "amc", "csv"

struct ExportOutputs {
  ExportFormat format = ExportFormat::bvh;
  std::filesystem::path out;
  std::filesystem::path out_asf;  // amc: where the ASF goes; empty for the other formats

  std::vector<std::filesystem::path> files() const;  // out, then out_asf when there is one
};

// --format NAME (empty: from --out's extension, .bvh, .amc or .csv in any case), --out FILE and
// --out-asf FILE (amc only; default --out with the extension .asf).
ExportOutputs resolve_export_outputs(std::string_view format, const std::filesystem::path& out,
                                     const std::filesystem::path& out_asf);

// Poses (frames x bones) one export holds in memory at once: about 1.3 GB of local poses.
inline constexpr double kMaxExportPoses = 2e7;
inline constexpr double kMaxExportRate = 100000.0;  // Hz

// The frame times asked for.
struct ExportTiming {
  SampleMode mode = SampleMode::raw;
  std::optional<int> cycles;      // loop mode: this many cycles (default 1), >= 1
  std::optional<double> seconds;  // loop mode: this many seconds instead, finite >= 0
  std::optional<double> rate;     // Hz, in (0, kMaxExportRate]; default the clip's fps
};

// Refuses --cycles or --seconds outside loop mode and values outside their ranges; needs no
// clip, so a command can check before it builds or fetches one.
void check_export_timing(const ExportTiming& timing);

// What the clip offers.
struct ExportClip {
  double duration = 0.0;     // raw duration, seconds
  double fps = 0.0;          // raw frame rate
  double loop_period = 0.0;  // loop mode: seconds per cycle, > 0
  std::size_t bone_count = 0;
};

// Frame i is the pose at frame_time(i) = i / rate, for i = 0 .. frames - 1.
struct ExportPlan {
  SampleMode mode = SampleMode::raw;
  double rate = 0.0;
  std::size_t frames = 0;
  double duration = 0.0;  // raw and fit: the clip's; loop: cycles x period, or the seconds

  double frame_time(std::size_t frame) const noexcept { return static_cast<double>(frame) / rate; }
};

// check_export_timing, then frames = floor(duration * rate) + 1 (the last frame of a clip at
// its own rate included despite rounding), at most kMaxExportPoses poses.
ExportPlan plan_export(const ExportTiming& timing, const ExportClip& clip);

// The exported frames: `motion` holds plan.frames frames of `asf`'s channels (AMC layout and
// units), frame i at plan.frame_time(i); its header_comment is the AMC file's first comment.
struct ExportedFrames {
  AsfSkeleton asf;  // the clip's skeleton (a BVH clip's root keeps its own name)
  AmcMotion motion;
  ExportPlan plan;
};

// The frames of `values` (frame-major, every channel of `asf` per frame, angles in `angle`),
// with their AMC comment "exported by PROGRAM: MODE mode of SOURCE, RATE Hz". Throws unless
// there are exactly plan.frames frames.
ExportedFrames make_exported_frames(AsfSkeleton asf, AngleUnit angle, std::vector<double> values,
                                    const ExportPlan& plan, std::string_view program,
                                    std::string_view source);

// BVH text (write_bvh, bvh_writer.hpp) of the frames' local poses.
std::string export_bvh(const ExportedFrames& frames);

struct AsfAmcText {
  std::string asf;
  std::string amc;
};
// ASF and AMC texts. An ASF root is always "root" (AMC frames name it so), so a BVH root is
// renamed, refused when another bone already has that name; names with whitespace are refused.
AsfAmcText export_asf_amc(const ExportedFrames& frames);

// CSV: a header row, then per frame `frame`, `time`, every channel `<bone>.<dof>` (AMC layout
// and units), `root.x/y/z` (the root's world position) and `<bone>.tip.x/y/z` for every bone,
// numbers in Python's repr spelling.
void write_export_csv(std::ostream& out, const ExportedFrames& frames);

// How a caller writes one output file: create or truncate `path`, let `body` write it.
using ExportFileWriter = std::function<void(const std::filesystem::path& path,
                                            const std::function<void(std::ostream&)>& body)>;

// The output files of `outputs.format`, each through `write_file`. The BVH, ASF and AMC texts
// are made (and refused) before any file is created.
void write_export(const ExportedFrames& frames, const ExportOutputs& outputs,
                  const ExportFileWriter& write_file);

// "wrote OUT[ and OUT_ASF]: N frames at R Hz (D s, MODE mode)", what both commands print.
std::string export_summary(const ExportOutputs& outputs, const ExportPlan& plan);

}  // namespace mocap::motion
