#include "hair/viewer/viewer.h"

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellPicker.h>
#include <vtkCoordinate.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLabeledDataMapper.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSliderRepresentation2D.h>
#include <vtkSliderWidget.h>
#include <vtkStringArray.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

namespace hair::viewer {
namespace {

/// Camera interaction of the trackball style, but no built-in key bindings: every key goes to
/// the application.
class KeyStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static KeyStyle* New();
  vtkTypeMacro(KeyStyle,
               vtkInteractorStyleTrackballCamera) std::function<void(const std::string&)> on_key;
  std::function<void(int, int)> on_click;

  void OnChar() override {}
  void OnKeyPress() override {
    if (on_key) on_key(this->Interactor->GetKeySym() ? this->Interactor->GetKeySym() : "");
  }
  void OnLeftButtonDown() override {
    this->Interactor->GetEventPosition(press_);
    vtkInteractorStyleTrackballCamera::OnLeftButtonDown();
  }
  void OnLeftButtonUp() override {
    vtkInteractorStyleTrackballCamera::OnLeftButtonUp();
    int* up = this->Interactor->GetEventPosition();
    if (on_click && std::abs(up[0] - press_[0]) + std::abs(up[1] - press_[1]) <= 2)
      on_click(up[0], up[1]);
  }

 private:
  int press_[2] = {0, 0};
};
vtkStandardNewMacro(KeyStyle);

void set_flat(vtkActor* actor, const float rgb[3], float width) {
  vtkProperty* p = actor->GetProperty();
  p->SetColor(rgb[0], rgb[1], rgb[2]);
  p->SetLineWidth(width);
  p->SetAmbient(1.0);
  p->SetDiffuse(0.0);
  p->SetSpecular(0.0);
  p->LightingOff();
}

vtkSmartPointer<vtkPoints> make_points(std::span<const Vec3f> positions) {
  // One copy of the packed xyz floats (a Vec3f is exactly three floats).
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  vtkNew<vtkFloatArray> data;
  data->SetNumberOfComponents(3);
  data->SetNumberOfTuples(static_cast<vtkIdType>(positions.size()));
  if (!positions.empty())
    std::memcpy(data->GetPointer(0), positions.data(), positions.size() * sizeof(Vec3f));
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetData(data);
  return points;
}

vtkSmartPointer<vtkCellArray> make_lines(const CurveSet& curves) {
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  for (int c = 0; c < curves.curves_num(); ++c) {
    const IndexRange pts = curves.points(c);
    lines->InsertNextCell(pts.size);
    for (const int p : pts) lines->InsertCellPoint(p);
  }
  return lines;
}

unsigned char to_byte(float v) {
  return static_cast<unsigned char>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
}

}  // namespace

struct Viewer::Impl {
  ViewerOptions options;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkRenderer> overlay;  // the selection, always drawn on top
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderWindowInteractor> interactor;
  vtkNew<vtkPolyData> groom;
  vtkNew<vtkPolyData> groom_lod;
  vtkNew<vtkPolyDataMapper> groom_mapper;
  vtkNew<vtkActor> groom_actor;
  int lod_curves = 10000;
  bool interacting = false;

  /// Rebuilds the thinned copy of the groom (shares the points, every k-th line).
  void rebuild_lod() {
    const vtkIdType lines = groom->GetNumberOfLines();
    if (lod_curves <= 0 || lines <= lod_curves) {
      groom_lod->ShallowCopy(groom);
      return;
    }
    const vtkIdType step = (lines + lod_curves - 1) / lod_curves;
    vtkNew<vtkCellArray> thin;
    vtkCellArray* source = groom->GetLines();
    vtkNew<vtkIdList> ids;
    for (vtkIdType c = 0; c < lines; c += step) {
      source->GetCellAtId(c, ids);
      thin->InsertNextCell(ids);
    }
    // (The points and their colours are shared.)
    groom_lod->Initialize();
    groom_lod->SetPoints(groom->GetPoints());
    groom_lod->SetLines(thin);
    groom_lod->GetPointData()->SetScalars(groom->GetPointData()->GetScalars());
  }

  void show_lod(bool on) {
    interacting = on;
    groom_mapper->SetInputData(on ? groom_lod.Get() : groom.Get());
  }
  vtkNew<vtkPolyData> skin;
  vtkNew<vtkActor> skin_actor;
  vtkNew<vtkPolyData> guides;
  vtkNew<vtkActor> guides_actor;
  vtkNew<vtkPolyData> selection;
  vtkNew<vtkActor> selection_actor;
  vtkNew<vtkPolyData> labels;
  vtkNew<vtkActor2D> labels_actor;
  vtkNew<vtkTextActor> status;
  vtkNew<vtkTextActor> help;
  vtkNew<vtkCellPicker> picker;
  std::map<std::string, std::vector<Vec3f>> selection_points;  // per role, for selection_box
  bool camera_set = false;
  std::map<Layer, vtkProp*> layers;
  vtkNew<vtkSliderRepresentation2D> slider_rep;
  vtkNew<vtkSliderWidget> slider;
  std::function<void(int)> on_slider;
  bool slider_wanted = false;

  void add_mapper(vtkPolyData* data, vtkActor* actor, bool scalars) {
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(data);
    if (scalars) {
      mapper->SetColorModeToDirectScalars();
      mapper->ScalarVisibilityOn();
    } else {
      mapper->ScalarVisibilityOff();
    }
    actor->SetMapper(mapper);
  }
};

Viewer::Viewer(const ViewerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.renderer->SetBackground(0.12, 0.12, 0.14);
  m.window->SetSize(options.width, options.height);
  m.window->SetNumberOfLayers(2);
  m.window->SetMultiSamples(0);
  m.window->SetWindowName("hairdeform-view");
  if (options.offscreen) m.window->SetOffScreenRendering(1);
  m.renderer->SetLayer(0);
  m.overlay->SetLayer(1);
  m.overlay->InteractiveOff();
  m.overlay->SetActiveCamera(m.renderer->GetActiveCamera());
  m.window->AddRenderer(m.renderer);
  m.window->AddRenderer(m.overlay);

  const float hair[3] = {0.72f, 0.62f, 0.48f};
  m.groom_mapper->SetInputData(m.groom);
  m.groom_mapper->SetColorModeToDirectScalars();
  m.groom_mapper->ScalarVisibilityOn();
  m.groom_actor->SetMapper(m.groom_mapper);
  set_flat(m.groom_actor, hair, 1.0f);
  m.groom_actor->GetProperty()->SetOpacity(1.0);
  m.renderer->AddActor(m.groom_actor);

  m.add_mapper(m.skin, m.skin_actor, false);
  m.skin_actor->GetProperty()->SetColor(0.85, 0.7, 0.62);
  m.skin_actor->GetProperty()->SetOpacity(0.35);
  m.renderer->AddActor(m.skin_actor);

  const float guide[3] = {0.35f, 0.85f, 0.35f};
  m.add_mapper(m.guides, m.guides_actor, false);
  set_flat(m.guides_actor, guide, 2.0f);
  m.guides_actor->VisibilityOff();
  m.renderer->AddActor(m.guides_actor);

  m.add_mapper(m.selection, m.selection_actor, true);
  set_flat(m.selection_actor, Palette::kSelectedCurve, 4.0f);
  m.overlay->AddActor(m.selection_actor);

  vtkNew<vtkLabeledDataMapper> label_mapper;
  label_mapper->SetInputData(m.labels);
  label_mapper->SetLabelModeToLabelFieldData();
  label_mapper->SetFieldDataName("labels");  // a point data array of the label anchors
  label_mapper->GetLabelTextProperty()->SetFontSize(14);
  label_mapper->GetLabelTextProperty()->SetColor(1, 1, 1);
  label_mapper->GetLabelTextProperty()->ShadowOn();
  m.labels_actor->SetMapper(label_mapper);
  m.overlay->AddActor2D(m.labels_actor);

  m.status->GetTextProperty()->SetFontSize(14);
  m.status->GetTextProperty()->SetColor(0.9, 0.9, 0.9);
  m.status->SetDisplayPosition(10, 10);
  m.overlay->AddActor2D(m.status);
  m.help->GetTextProperty()->SetFontSize(14);
  m.help->GetTextProperty()->SetColor(0.95, 0.95, 0.7);
  m.help->GetTextProperty()->SetVerticalJustificationToTop();
  m.help->GetTextProperty()->SetBackgroundColor(0, 0, 0);
  m.help->GetTextProperty()->SetBackgroundOpacity(0.6);
  m.help->SetDisplayPosition(10, options.height - 10);
  m.help->VisibilityOff();
  m.overlay->AddActor2D(m.help);

  m.picker->SetTolerance(0.004);
  m.picker->PickFromListOn();
  m.picker->AddPickList(m.groom_actor);
  m.layers = {{Layer::Groom, m.groom_actor},
              {Layer::Skin, m.skin_actor},
              {Layer::Guides, m.guides_actor},
              {Layer::Selection, m.selection_actor}};
  m.window->SetInteractor(m.interactor);
}

Viewer::~Viewer() = default;

void Viewer::update_groom(const CurveSet& deformed, std::span<const float> curve_values,
                          std::span<const std::uint8_t> uncaptured) {
  Impl& m = *impl_;
  m.groom->SetPoints(make_points(deformed.positions()));
  if (m.groom->GetNumberOfLines() != deformed.curves_num()) m.groom->SetLines(make_lines(deformed));
  // Per point colours: each curve's colour shaded so that the groom's shape reads in a still.
  // A root-to-tip ramp (roots darker, as hair shadows itself near the scalp) times a diffuse
  // term of the strand's tangent under a fixed light (Kajiya-Kay: sqrt(1 - (T.L)^2), brightest
  // where the strand runs across the light).
  const Vec3f light = Vec3f(0.35f, 0.85f, 0.4f).normalized();
  const std::span<const Vec3f> positions = deformed.positions();
  vtkNew<vtkUnsignedCharArray> colors;
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(deformed.points_num());
  float lo = 0.0f, hi = 1.0f;
  if (!curve_values.empty()) {
    lo = *std::min_element(curve_values.begin(), curve_values.end());
    hi = *std::max_element(curve_values.begin(), curve_values.end());
    if (hi <= lo) hi = lo + 1.0f;
  }
  for (int c = 0; c < deformed.curves_num(); ++c) {
    float rgb[3] = {0.72f, 0.62f, 0.48f};
    if (!curve_values.empty()) {
      // Dark green to yellow: keeps clear of the selection's reds and blues.
      const float t = (curve_values[c] - lo) / (hi - lo);
      rgb[0] = 0.15f + 0.85f * t;
      rgb[1] = 0.45f + 0.5f * t;
      rgb[2] = 0.15f;
    }
    const bool flat = !uncaptured.empty() && uncaptured[c];
    if (flat) {
      // Uncaptured curves stay pure magenta, unshaded, so that they stand out.
      rgb[0] = 1.0f;
      rgb[1] = 0.0f;
      rgb[2] = 1.0f;
    }
    const IndexRange pts = deformed.points(c);
    for (int j = 0; j < pts.size; ++j) {
      float shade = 1.0f;
      if (!flat && pts.size > 1) {
        const int a = std::max(j - 1, 0);
        const int b = std::min(j + 1, pts.size - 1);
        const Vec3f tangent = positions[pts.start + b] - positions[pts.start + a];
        const float length = tangent.norm();
        const float along = length > 0.0f ? tangent.dot(light) / length : 0.0f;
        const float diffuse = std::sqrt(std::max(0.0f, 1.0f - along * along));
        const float ramp = 0.45f + 0.55f * float(j) / float(pts.size - 1);
        shade = ramp * (0.4f + 0.75f * diffuse);
      }
      colors->SetTypedTuple(pts.start + j, std::array<unsigned char, 3>{to_byte(rgb[0] * shade),
                                                                        to_byte(rgb[1] * shade),
                                                                        to_byte(rgb[2] * shade)}
                                               .data());
    }
  }
  colors->SetName("colors");
  m.groom->GetCellData()->SetScalars(nullptr);
  m.groom->GetPointData()->SetScalars(colors);
  m.groom->Modified();
  m.rebuild_lod();
  if (!m.camera_set) reset_camera();
}

void Viewer::update_skin(const Mesh& skin, std::span<const Vec3f> positions) {
  Impl& m = *impl_;
  m.skin->SetPoints(make_points(positions));
  if (m.skin->GetNumberOfPolys() != skin.faces_num()) {
    vtkNew<vtkCellArray> polys;
    for (int f = 0; f < skin.faces_num(); ++f) {
      const IndexRange c = skin.face_corners(f);
      polys->InsertNextCell(c.size);
      for (const int k : c) polys->InsertCellPoint(skin.corner_points()[k]);
    }
    m.skin->SetPolys(polys);
  }
  m.skin->Modified();
}

void Viewer::update_guides(const CurveSet& guides) {
  Impl& m = *impl_;
  m.guides->SetPoints(make_points(guides.positions()));
  if (m.guides->GetNumberOfLines() != guides.curves_num()) m.guides->SetLines(make_lines(guides));
  m.guides->Modified();
}

void Viewer::update_selection(const CurveSet& debug) {
  Impl& m = *impl_;
  m.selection_points.clear();
  const Attribute* roles = debug.curve_attributes().find("debug_role");
  const Attribute* weights = debug.curve_attributes().find("weight");
  const Attribute* extended = debug.point_attributes().find("extrapolated");
  vtkNew<vtkUnsignedCharArray> colors;
  colors->SetName("colors");
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(debug.points_num());
  vtkNew<vtkPoints> label_points;
  vtkNew<vtkStringArray> label_text;
  label_text->SetName("labels");
  const auto positions = debug.positions();
  for (int c = 0; c < debug.curves_num(); ++c) {
    const std::string role = roles != nullptr ? roles->values<std::string>()[c] : "curve";
    const IndexRange pts = debug.points(c);
    for (const int p : pts) {
      const bool ext = extended != nullptr && extended->values<std::int32_t>()[p] != 0;
      const float* rgb = Palette::kSelectedCurve;
      if (role == "guide_rest" || role == "blended_rest")
        rgb = ext ? Palette::kRestExtension : Palette::kRestGuide;
      if (role == "guide_anim" || role == "blended_anim")
        rgb = ext ? Palette::kAnimExtension : Palette::kAnimGuide;
      colors->SetTypedTuple(
          p,
          std::array<unsigned char, 3>{to_byte(rgb[0]), to_byte(rgb[1]), to_byte(rgb[2])}.data());
      m.selection_points[role].push_back(positions[p]);
    }
    if (role == "guide_anim" && weights != nullptr && pts.size > 0) {
      const Vec3f& at = positions[pts.last()];
      label_points->InsertNextPoint(at.x(), at.y(), at.z());
      char text[32];
      std::snprintf(text, sizeof(text), "%.3f", weights->values<float>()[c]);
      label_text->InsertNextValue(text);
    }
  }
  m.selection->SetPoints(make_points(positions));
  m.selection->SetLines(make_lines(debug));
  m.selection->GetPointData()->SetScalars(colors);
  m.selection->Modified();
  m.labels->SetPoints(label_points);
  m.labels->GetPointData()->Initialize();
  m.labels->GetPointData()->AddArray(label_text);
  m.labels->Modified();
}

void Viewer::update_status(const std::string& text) { impl_->status->SetInput(text.c_str()); }

void Viewer::set_help(const std::string& text, bool visible) {
  impl_->help->SetInput(text.c_str());
  impl_->help->SetVisibility(visible ? 1 : 0);
}

void Viewer::set_visible(Layer layer, bool on) {
  if (layer == Layer::Uncaptured) return;  // drawn within the groom's colours
  impl_->layers.at(layer)->SetVisibility(on ? 1 : 0);
  if (layer == Layer::Selection) impl_->labels_actor->SetVisibility(on ? 1 : 0);
}

bool Viewer::visible(Layer layer) const {
  if (layer == Layer::Uncaptured) return true;
  return impl_->layers.at(layer)->GetVisibility() != 0;
}

void Viewer::reset_camera() {
  Impl& m = *impl_;
  m.renderer->ResetCamera();
  m.renderer->GetActiveCamera()->Azimuth(35.0);
  m.renderer->GetActiveCamera()->Elevation(10.0);
  m.renderer->ResetCamera();
  m.renderer->ResetCameraClippingRange();
  m.camera_set = true;
}

void Viewer::orbit(double degrees) { impl_->renderer->GetActiveCamera()->Azimuth(degrees); }

void Viewer::set_interaction_lod(int curves) {
  impl_->lod_curves = curves;
  impl_->rebuild_lod();
}

void Viewer::set_interacting(bool interacting) { impl_->show_lod(interacting); }

void Viewer::render() {
  impl_->renderer->ResetCameraClippingRange();
  impl_->window->Render();
}

void Viewer::save_png(const std::filesystem::path& path) {
  render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(impl_->window);
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
}

ScreenBox Viewer::selection_box(const std::string& role) {
  Impl& m = *impl_;
  ScreenBox box{1 << 30, 1 << 30, -1, -1};
  const auto it = m.selection_points.find(role);
  if (it == m.selection_points.end()) return ScreenBox{};
  const int height = m.window->GetSize()[1];
  vtkNew<vtkCoordinate> coordinate;
  coordinate->SetCoordinateSystemToWorld();
  for (const Vec3f& p : it->second) {
    coordinate->SetValue(p.x(), p.y(), p.z());
    const int* d = coordinate->GetComputedDisplayValue(m.renderer);
    const int x = d[0];
    const int y = height - 1 - d[1];
    box.x0 = std::min(box.x0, x);
    box.y0 = std::min(box.y0, y);
    box.x1 = std::max(box.x1, x);
    box.y1 = std::max(box.y1, y);
  }
  return box;
}

int Viewer::pick_curve(int x, int y) {
  Impl& m = *impl_;
  const int height = m.window->GetSize()[1];
  if (m.picker->Pick(x, height - 1 - y, 0.0, m.renderer) == 0) return -1;
  return static_cast<int>(m.picker->GetCellId());
}

void Viewer::set_frame_slider(int first, int last, int value, std::function<void(int)> on_change) {
  Impl& m = *impl_;
  m.slider_rep->SetMinimumValue(first);
  m.slider_rep->SetMaximumValue(std::max(last, first + 1));
  m.slider_rep->SetValue(value);
  m.slider_rep->SetTitleText("frame");
  m.slider_rep->GetPoint1Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  m.slider_rep->GetPoint1Coordinate()->SetValue(0.55, 0.06);
  m.slider_rep->GetPoint2Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  m.slider_rep->GetPoint2Coordinate()->SetValue(0.97, 0.06);
  m.slider_rep->SetSliderLength(0.02);
  m.slider_rep->SetSliderWidth(0.03);
  m.slider_rep->SetTubeWidth(0.005);
  m.slider_rep->SetLabelFormat("%.0f");
  m.on_slider = std::move(on_change);
  m.slider_wanted = true;
}

void Viewer::set_frame_slider_value(int value) { impl_->slider_rep->SetValue(value); }

void Viewer::quit() { impl_->interactor->TerminateApp(); }

void Viewer::run(const std::function<void(const std::string&)>& on_key,
                 const std::function<void(int)>& on_pick, const std::function<void()>& on_tick) {
  Impl& m = *impl_;
  vtkNew<KeyStyle> style;
  style->on_key = [&](const std::string& key) {
    on_key(key);
    render();
  };
  style->on_click = [&](int x, int y) {
    const int height = m.window->GetSize()[1];
    const int curve = pick_curve(x, height - 1 - y);
    if (curve >= 0) on_pick(curve);
    render();
  };
  m.interactor->SetInteractorStyle(style);
  m.interactor->Initialize();
  struct Tick {
    const std::function<void()>* fn;
    Viewer* viewer;
  } tick{&on_tick, this};
  vtkNew<vtkCallbackCommand> timer;
  timer->SetClientData(&tick);
  timer->SetCallback([](vtkObject*, unsigned long, void* data, void*) {
    auto* t = static_cast<Tick*>(data);
    (*t->fn)();
    t->viewer->render();
  });
  m.interactor->AddObserver(vtkCommand::TimerEvent, timer);
  vtkNew<vtkCallbackCommand> slid;
  slid->SetClientData(this);
  slid->SetCallback([](vtkObject*, unsigned long, void* data, void*) {
    auto* v = static_cast<Viewer*>(data);
    const int frame = static_cast<int>(std::lround(v->impl_->slider_rep->GetValue()));
    if (v->impl_->on_slider) v->impl_->on_slider(frame);
    v->render();
  });
  // Thinned groom while the camera moves.
  vtkNew<vtkCallbackCommand> start_motion;
  start_motion->SetClientData(this);
  start_motion->SetCallback([](vtkObject*, unsigned long, void* data, void*) {
    static_cast<Viewer*>(data)->impl_->show_lod(true);
  });
  vtkNew<vtkCallbackCommand> end_motion;
  end_motion->SetClientData(this);
  end_motion->SetCallback([](vtkObject*, unsigned long, void* data, void*) {
    static_cast<Viewer*>(data)->impl_->show_lod(false);
    static_cast<Viewer*>(data)->render();
  });
  style->AddObserver(vtkCommand::StartInteractionEvent, start_motion);
  style->AddObserver(vtkCommand::EndInteractionEvent, end_motion);
  if (m.slider_wanted) {
    m.slider->SetInteractor(m.interactor);
    m.slider->SetRepresentation(m.slider_rep);
    m.slider->SetAnimationModeToJump();
    m.slider->AddObserver(vtkCommand::InteractionEvent, slid);
    m.slider->EnabledOn();
  }
  m.interactor->CreateRepeatingTimer(42);
  render();
  m.interactor->Start();
}

}  // namespace hair::viewer
