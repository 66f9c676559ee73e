// Frame sequences: a scene's morphs and camera path at a frame, and the file each frame goes to.
//
// Frame i of N has t = i / (N − 1) (0 for a single frame). A morphing object's vertices are
// p = (1 − s)·p₀ + s·p₁ with s = ease(t); its normals are those of the frame's own geometry
// (prepare() computes them from the blended positions, by the object's rule), never blended.
// The camera's eye and look_at follow their keys ([[camera.keys]]) linearly, each on its own:
// before its first key and after its last it stays there; with no keys it is [camera]'s.
#pragma once

#include <optional>
#include <string>

#include "shadelab/scene.h"

namespace shadelab {

// s for t in [0, 1].
double eased(Ease ease, double t);

// t of frame `frame` of the scene's animation.
double frame_time(const Scene& scene, int frame);

// The camera at `frame`.
CameraDesc camera_at(const Scene& scene, int frame);

// The scene at `frame` (0 … frames − 1): every morph blended, the camera on its path. The copy
// keeps no morph targets and one frame; a morphing object loses its analytic shape (the
// reference core has no true surface for a blend).
Scene scene_at_frame(const Scene& scene, int frame);

// The one frame `--frame` names (frame 0 of an animated scene without it; a still scene as it
// is). Throws InputError("--frame N: …") for a frame the scene does not have.
Scene still_of(const Scene& scene, const std::optional<int>& frame);

// Frames a … b (inclusive) of a sequence, from "--frames a:b" or "--frames a".
struct FrameRange {
  int first = 0, last = 0;
  int count() const { return last - first + 1; }
};
// Parses `text` against a scene of `frames` frames; throws InputError("--frames …: why").
FrameRange parse_frame_range(const std::string& text, int frames);

// An output name with one frame-number field, printf's %d or %0Nd (N ≤ 9; "%%" is a literal
// %): true when `pattern` has one, false when it has none; throws InputError("<flag> <pattern>:
// why") for any other % directive or more than one field.
bool has_frame_field(const std::string& pattern, const std::string& flag);
// The name of frame `frame`: the field replaced by the number (a pattern without a field is
// returned as it is).
std::string frame_file(const std::string& pattern, int frame);

}  // namespace shadelab
