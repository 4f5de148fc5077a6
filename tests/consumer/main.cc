// Embeds hair::core and hair::io from an installed hairdeform: writes a small groom and its
// guides as .bgeo.sc, reads them back, captures and cooks one frame with the guides moved by a
// translation, and checks that every curve moved by that translation (SPEC §5: with every guide
// translated, each mode translates the groom).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "hair/io/formats.h"
#include "hair/node.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer WORK_DIR\n");
    return 2;
  }
  const std::filesystem::path work = argv[1];
  const std::vector<int> counts(50, 8);
  hair::CurveSet groom(counts);
  const auto p = groom.positions_for_write();
  for (int c = 0; c < groom.curves_num(); ++c) {
    for (int j = 0; j < 8; ++j)
      p[c * 8 + j] = hair::Vec3f(float(c % 10), float(c / 10), 0.5f * float(j));
  }
  std::vector<int> guide_ids;
  for (int c = 0; c < groom.curves_num(); c += 3) guide_ids.push_back(c);
  const hair::CurveSet guides = groom.subset(guide_ids);
  hair::io::write_geometry(work / "groom.bgeo.sc", hair::io::from_curves(groom));
  hair::io::write_geometry(work / "guides.bgeo.sc", hair::io::from_curves(guides));
  const hair::CurveSet groom_rest = hair::io::read_curves(work / "groom.bgeo.sc");
  const hair::CurveSet guides_rest = hair::io::read_curves(work / "guides.bgeo.sc");

  const hair::Vec3f move(1.0f, -2.0f, 3.0f);
  hair::CurveSet guides_anim = guides_rest;
  for (hair::Vec3f& q : guides_anim.positions_for_write()) q += move;

  const hair::NodeSetup setup = hair::setup_node(groom_rest, guides_rest, nullptr, hair::Params{});
  hair::FrameWorkspace workspace;
  hair::FrameResult result;
  hair::cook_frame(setup, groom_rest, guides_rest, guides_anim, nullptr, {}, workspace, result);
  if (result.deformed.points_num() != groom_rest.points_num()) {
    std::fprintf(stderr, "consumer: %d of %d points deformed\n", result.deformed.points_num(),
                 groom_rest.points_num());
    return 1;
  }
  double worst = 0.0;
  for (int i = 0; i < groom_rest.points_num(); ++i) {
    const hair::Vec3f expected = groom_rest.positions()[i] + move;
    worst = std::max(worst, double((result.deformed.positions()[i] - expected).norm()));
  }
  std::printf("consumer: %d curves cooked, largest distance from the translated groom %.3g\n",
              result.deformed.curves_num(), worst);
  return worst < 1e-4 ? 0 : 1;
}
