// Progress of a run: a bar with rate and ETA on a terminal, plain periodic lines otherwise.
#pragma once

#include <iosfwd>
#include <memory>

#include "stages/stage.h"

namespace tistsl::pipeline {

// A kSerial sink (it sees frames in order) that reports to `out`. `terminal`: redraws one line
// "[#####     ] 5/10 frames 1.2 fps ETA 4 s"; otherwise prints "frame 5/10, 1.2 fps, ETA 4 s"
// about every tenth of the run and at the end. `out` must outlive the sink.
std::unique_ptr<stages::SinkStage> create_progress_sink(std::ostream& out, bool terminal);

}  // namespace tistsl::pipeline
