// `lanteri stylize --report DIR`: a before/after report an artist can open from disk.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cli_common.h"

namespace lanteri::cli {

struct ReportInput {
  std::string dir;                    // the folder to write (made if absent)
  std::string input;                  // INPUT as given on the command line
  std::string look;                   // the look's name: a preset, a params file, or the flags
  std::string look_description;       // one line, may be empty
  std::string command_line;           // how the report was made
  int size = 800;                     // render width and height in pixels
  const MatrixX3d* before = nullptr;  // V  #V by 3 input positions
  const MatrixX3d* after = nullptr;   // #V by 3 stylized positions
  const MatrixX3i* F = nullptr;       // F  #F by 3
  const std::vector<int>* labels = nullptr;                    // #F region per face
  const std::map<std::string, Landmark>* landmarks = nullptr;  // on the input
  json parameters;  // the look used (as --save-params writes it)
  json summary;     // vertices, regions, anchors, solver
  json seconds;     // the stylization's timings
};

// Makes the report folder and returns where the stylized mesh goes when no -o is given.
std::string report_mesh_path(const std::string& dir);

// Writes DIR/report.json (parameters, timings, measurements before/after) and DIR/report.html;
// where Blender is installed also DIR/images/*.png (front, three-quarter and side, plain and
// with the plane colours) and DIR/side_by_side.png (before | after, front and three-quarter).
// Where it is not, the page says so and a warning goes to stderr.
void write_report(const ReportInput& in);

}  // namespace lanteri::cli
