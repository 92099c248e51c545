#pragma once
// Where the detector's pictures come from (DESIGN §2: core/ is handed an ImageSource). The camera
// driver implements it in flight, the SITL runner with the emulated camera's frames, a test with
// a vector. The source owns the pixels; the detector holds at most one capture at a time and
// gives it back with release() as soon as it is done with it (defects written, crops cut).
#include <cstdint>
#include <string_view>

#include "core/exec/clock.hpp"
#include "core/vision/georef.hpp"
#include "core/vision/image.hpp"

namespace gatsbi::vision {

// One picture and where it was taken.
struct Capture {
  ImageView image;               // RGB8; valid until release()
  CameraPose pose;               // the camera (optical frame) in local ENU at the exposure
  std::uint32_t capture_index = 0;  // its row in captures.csv
  exec::TimeUs t_us = 0;         // exposure time on the executive's clock
  std::string_view image_name;   // its file in the run folder ("images/000003.pgm"); may be empty
};

class ImageSource {
 public:
  virtual ~ImageSource() = default;
  // The oldest picture not handed out yet, if any. Never blocks.
  virtual bool next(Capture& out) = 0;
  // The detector is done with a picture next() handed out: its memory may be reused.
  virtual void release(const Capture& capture) = 0;
};

}  // namespace gatsbi::vision
