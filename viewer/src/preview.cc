#include "hair/viewer/preview.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCameraPass.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkLookupTable.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderPassCollection.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSequencePass.h>
#include <vtkValuePass.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace hair::viewer {

struct PreviewRenderer::Impl {
  int width;
  int height;
  std::optional<PreviewCamera> camera;
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkPolyDataMapper> mapper;
  vtkNew<vtkActor> actor;
  vtkNew<vtkLookupTable> colours;
  vtkNew<vtkValuePass> value_pass;
  vtkNew<vtkCameraPass> camera_pass;
};

PreviewRenderer::PreviewRenderer(int width, int height, std::optional<PreviewCamera> camera)
    : impl_(std::make_unique<Impl>()) {
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || *display == '\0') {
    throw std::runtime_error(
        "rendering needs an X display (Debian's VTK renders through X): run under xvfb-run");
  }
  if (width < 16 || height < 16 || width > 16384 || height > 16384) {
    throw std::invalid_argument("render size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 16x16 .. 16384x16384");
  }
  Impl& m = *impl_;
  m.width = width;
  m.height = height;
  m.camera = camera;
  m.window->SetOffScreenRendering(1);
  m.window->SetSize(width, height);
  m.window->SetMultiSamples(0);  // value and colour passes must cover the same pixels
  m.window->AddRenderer(m.renderer);
  m.renderer->SetBackground(0, 0, 0);
  m.mapper->SetInputData(m.poly);
  m.mapper->SetScalarModeToUsePointFieldData();
  m.mapper->SelectColorArray("shade");
  m.mapper->SetLookupTable(m.colours);
  m.mapper->SetScalarRange(0.0, 1.0);
  m.mapper->ScalarVisibilityOn();
  // Dark roots to light tips.
  m.colours->SetHueRange(0.08, 0.11);
  m.colours->SetSaturationRange(0.75, 0.45);
  m.colours->SetValueRange(0.25, 0.95);
  m.colours->Build();
  m.actor->SetMapper(m.mapper);
  m.actor->GetProperty()->SetLighting(false);
  m.actor->GetProperty()->SetLineWidth(1.0f);
  m.renderer->AddActor(m.actor);
  vtkNew<vtkRenderPassCollection> passes;
  passes->AddItem(m.value_pass);
  vtkNew<vtkSequencePass> sequence;
  sequence->SetPasses(passes);
  m.camera_pass->SetDelegatePass(sequence);
}

PreviewRenderer::~PreviewRenderer() = default;

PreviewImage PreviewRenderer::render(const CurveSet& curves, std::span<const Vec3f> velocity,
                                     std::span<const Vec3f> acceleration, double fps) {
  Impl& m = *impl_;
  const int n = curves.points_num();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(n);
  for (int i = 0; i < n; ++i) {
    const Vec3f& p = curves.positions()[i];
    points->SetPoint(i, p.x(), p.y(), p.z());
  }
  vtkNew<vtkIdTypeArray> offsets;
  vtkNew<vtkIdTypeArray> connectivity;
  offsets->SetNumberOfValues(curves.curves_num() + 1);
  connectivity->SetNumberOfValues(n);
  vtkNew<vtkFloatArray> shade;
  shade->SetName("shade");
  shade->SetNumberOfValues(n);
  for (int c = 0; c <= curves.curves_num(); ++c) offsets->SetValue(c, curves.offsets()[c]);
  for (int c = 0; c < curves.curves_num(); ++c) {
    const IndexRange pts = curves.points(c);
    for (int j = 0; j < pts.size; ++j) {
      connectivity->SetValue(pts.start + j, pts.start + j);
      shade->SetValue(pts.start + j, pts.size > 1 ? float(j) / float(pts.size - 1) : 0.0f);
    }
  }
  vtkNew<vtkCellArray> lines;
  lines->SetData(offsets, connectivity);
  m.poly->Initialize();
  m.poly->SetPoints(points);
  m.poly->SetLines(lines);
  m.poly->GetPointData()->AddArray(shade);

  vtkCamera* cam = m.renderer->GetActiveCamera();
  if (!m.camera) {
    // Framed once on the first frame, then fixed so the vectors show the hair's motion only.
    const Bounds3f b = compute_bounds(curves.positions());
    PreviewCamera framed;
    framed.target = b.empty() ? Vec3f::Zero() : Vec3f(0.5f * (b.min + b.max));
    const float radius = b.empty() ? 1.0f : std::max(0.5f * (b.max - b.min).norm(), 1e-6f);
    const float half_fov = 0.5f * framed.fov * float(M_PI) / 180.0f;
    framed.eye = framed.target + Vec3f(0, 0, 1.05f * radius / std::sin(half_fov));
    m.camera = framed;
  }
  const PreviewCamera& c = *m.camera;
  cam->SetPosition(c.eye.x(), c.eye.y(), c.eye.z());
  cam->SetFocalPoint(c.target.x(), c.target.y(), c.target.z());
  cam->SetViewUp(c.up.x(), c.up.y(), c.up.z());
  cam->SetViewAngle(c.fov);
  m.renderer->ResetCameraClippingRange();

  PreviewImage out;
  out.width = m.width;
  out.height = m.height;
  out.camera = c;
  const double aspect = double(m.width) / double(m.height);
  vtkMatrix4x4* view = cam->GetModelViewTransformMatrix();
  vtkMatrix4x4* projection = cam->GetCompositeProjectionTransformMatrix(aspect, -1, 1);
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k < 4; ++k) {
      out.world_to_camera(r, k) = view->GetElement(r, k);
      out.world_to_ndc(r, k) = projection->GetElement(r, k);
    }
  }
  // Screen-space motion per point: where the point is a frame later / earlier, in pixels.
  const auto to_pixels = [&](const Vec3f& p) {
    const Eigen::Vector4d h = out.world_to_ndc * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
    return Eigen::Vector2d((h.x() / h.w() + 1.0) * 0.5 * m.width,
                           (h.y() / h.w() + 1.0) * 0.5 * m.height);
  };
  const char* names[4] = {"forward_u", "forward_v", "backward_u", "backward_v"};
  vtkNew<vtkFloatArray> motion[4];
  for (int k = 0; k < 4; ++k) {
    motion[k]->SetName(names[k]);
    motion[k]->SetNumberOfValues(n);
  }
  const float dt = static_cast<float>(1.0 / fps);
  for (int i = 0; i < n; ++i) {
    const Vec3f& p = curves.positions()[i];
    const Vec3f v = velocity.empty() ? Vec3f::Zero() : velocity[i];
    const Vec3f a = acceleration.empty() ? Vec3f::Zero() : acceleration[i];
    const Eigen::Vector2d here = to_pixels(p);
    const Eigen::Vector2d next = to_pixels(p + v * dt + 0.5f * a * dt * dt) - here;
    const Eigen::Vector2d previous = to_pixels(p - v * dt + 0.5f * a * dt * dt) - here;
    motion[0]->SetValue(i, float(next.x()));
    motion[1]->SetValue(i, float(next.y()));
    motion[2]->SetValue(i, float(previous.x()));
    motion[3]->SetValue(i, float(previous.y()));
  }
  for (int k = 0; k < 4; ++k) m.poly->GetPointData()->AddArray(motion[k]);

  // Colour and depth.
  m.renderer->SetPass(nullptr);
  m.window->Render();
  const int w = m.width;
  const int h = m.height;
  vtkNew<vtkFloatArray> rgba;
  m.window->GetRGBAPixelData(0, 0, w - 1, h - 1, 0, rgba);
  std::vector<float> z(static_cast<std::size_t>(w) * h);
  m.window->GetZbufferData(0, 0, w - 1, h - 1, z.data());
  double near_clip = 0.0;
  double far_clip = 0.0;
  cam->GetClippingRange(near_clip, far_clip);
  out.rgba.assign(static_cast<std::size_t>(w) * h * 4, 0.0f);
  out.depth.assign(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
  out.forward.assign(static_cast<std::size_t>(w) * h * 2, 0.0f);
  out.backward.assign(static_cast<std::size_t>(w) * h * 2, 0.0f);
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t src = static_cast<std::size_t>(y) * w + x;          // bottom row first
      const std::size_t dst = static_cast<std::size_t>(h - 1 - y) * w + x;  // top row first
      if (!(z[src] < 1.0f)) continue;
      covered[dst] = 1;
      for (int k = 0; k < 3; ++k) out.rgba[4 * dst + k] = rgba->GetValue(4 * src + k);
      out.rgba[4 * dst + 3] = 1.0f;
      const double ndc = 2.0 * z[src] - 1.0;
      out.depth[dst] = static_cast<float>(2.0 * far_clip * near_clip /
                                          ((far_clip + near_clip) - ndc * (far_clip - near_clip)));
    }
  }
  // Motion vectors: each component rendered as float values.
  m.renderer->SetPass(m.camera_pass);
  for (int k = 0; k < 4; ++k) {
    m.value_pass->SetInputArrayToProcess(VTK_SCALAR_MODE_USE_POINT_FIELD_DATA, names[k]);
    m.value_pass->SetInputComponentToProcess(0);
    m.window->Render();
    vtkFloatArray* values = m.value_pass->GetFloatImageDataArray(m.renderer);
    std::vector<float>& target = k < 2 ? out.forward : out.backward;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t src = static_cast<std::size_t>(y) * w + x;
        const std::size_t dst = static_cast<std::size_t>(h - 1 - y) * w + x;
        if (!covered[dst]) continue;
        const float value = values->GetValue(static_cast<vtkIdType>(src));
        target[2 * dst + (k % 2)] = std::isfinite(value) ? value : 0.0f;
      }
    }
  }
  m.renderer->SetPass(nullptr);
  return out;
}

}  // namespace hair::viewer
