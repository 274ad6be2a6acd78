// The default scene through VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper) and through
// stereobs, in one process, on the same volume: milliseconds per frame and the ratio.
//
//   ./dev vtk-bench [rounds]
//
// VTK renders each eye from the rig's eye position, aimed at the volume's centre, with the
// rig's vertical field of view, 256 x 256 pixels, one ray per pixel, trilinear interpolation,
// the same sample distance (render.step) and the paper's transfer function (gray = v / 255,
// opacity = alpha0 v / 255 per step). VTK's compositing stops a ray once less than 255/32767
// of the light is left; stereobs is timed at its default termination (1e-6) and again at
// VTK's, where both take about the same samples.
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/packet_caster.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/transfer_functions.h"
#include "stereobs/study/study_config.h"

namespace {

using namespace stereobs;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// stereobs rendering the pair from a prepared volume, as VTK renders from its own converted
// copy.
struct Ours {
  render::RenderSetup setup;
  render::PaddedVolume padded;
  render::PixelWindow frame;
  int64_t samples = 0;
  double right_mean = 0;  // of the right image

  Ours(const Config& config, const object::Volume& volume)
      : setup(render::CreateRenderSetup(config, object::ExtentOf(volume))),
        padded(render::Pad(volume)),
        frame{0, 0, setup.rig.params().width, setup.rig.params().height} {}

  double PairMs() {
    render::RenderCounters counters;
    const auto t0 = Clock::now();
    const render::StereoPair pair = setup.caster.RenderStereo(padded, setup.rig, frame, &counters);
    const double ms = Ms(t0, Clock::now());
    samples = counters.samples;
    double sum = 0;
    for (int64_t y = 0; y < frame.height; ++y)
      for (int64_t x = 0; x < frame.width; ++x) sum += pair.right(x, y);
    right_mean = sum / static_cast<double>(frame.width * frame.height);
    return ms;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 15;
  const int threads = 2;
  ThreadLimit limit(threads);
  const Config config = study::LoadConfig(std::nullopt, {});
  const object::ObjectModel model =
      object::CreateObjectModel(config, study::ReadRandomness(config));
  const object::Volume volume = model.Generate({object::Hypothesis::kPresent, 0});
  const auto& grid = std::get<Grid3<uint8_t>>(volume);
  const Extent3 e = grid.extent();
  const render::RenderSetup setup = render::CreateRenderSetup(config, e);
  const auto& paper = dynamic_cast<const render::PaperTransfer&>(setup.caster.transfer());
  const double step = setup.caster.settings().step;
  const render::RigParams& rig = setup.rig.params();

  // The volume as VTK image data: voxel (i, j, k) centred at world (i, j, k) - n/2 + 1/2.
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(e.nx), static_cast<int>(e.ny), static_cast<int>(e.nz));
  image->SetSpacing(1, 1, 1);
  image->SetOrigin(-static_cast<double>(e.nx) / 2 + 0.5, -static_cast<double>(e.ny) / 2 + 0.5,
                   -static_cast<double>(e.nz) / 2 + 0.5);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  std::memcpy(image->GetScalarPointer(), grid.data(), static_cast<size_t>(grid.size()));

  vtkNew<vtkPiecewiseFunction> opacity;  // per sample of length `step`
  opacity->AddPoint(0, 0);
  opacity->AddPoint(255, paper.alpha0());
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 0);
  color->AddRGBPoint(255, 1, 1, 1);
  vtkNew<vtkVolumeProperty> property;
  property->SetScalarOpacity(opacity);
  property->SetColor(color);
  property->SetScalarOpacityUnitDistance(step);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();

  vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
  mapper->SetInputData(image);
  mapper->SetSampleDistance(static_cast<float>(step));
  mapper->SetInteractiveSampleDistance(static_cast<float>(step));
  mapper->AutoAdjustSampleDistancesOff();
  mapper->LockSampleDistanceToInputSpacingOff();
  mapper->SetImageSampleDistance(1.0f);
  mapper->SetMinimumImageSampleDistance(1.0f);
  mapper->SetMaximumImageSampleDistance(1.0f);
  mapper->SetNumberOfThreads(threads);

  vtkNew<vtkVolume> actor;
  actor->SetMapper(mapper);
  actor->SetProperty(property);
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(actor);
  renderer->SetBackground(0, 0, 0);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(static_cast<int>(rig.width), static_cast<int>(rig.height));
  window->AddRenderer(renderer);
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetViewAngle(rig.fov_y * 180.0 / M_PI);
  camera->SetViewUp(0, 1, 0);
  camera->SetFocalPoint(0, 0, rig.convergence_z);
  camera->SetClippingRange(1, 1e5);

  auto render_eye = [&](render::Eye eye) {
    const Vec3 p = setup.rig.EyePosition(eye);
    camera->SetPosition(p.x, p.y, p.z);
    const auto t0 = Clock::now();
    window->Render();
    return Ms(t0, Clock::now());
  };
  render_eye(render::Eye::kLeft);  // the first frame also converts the volume

  Ours ours(config, volume);
  Ours ours_vtk(
      study::LoadConfig(std::nullopt, {"render.termination=" + std::to_string(255.0 / 32767.0)}),
      volume);
  // Rounds of: VTK's two eyes, our pair, our pair at VTK's termination, so that a slow moment
  // of the machine falls on all of them alike.
  std::vector<double> wall, cast, pair, pair_vtk;
  for (int r = 0; r < rounds; ++r) {
    for (const render::Eye eye : {render::Eye::kLeft, render::Eye::kRight}) {
      wall.push_back(render_eye(eye));
      cast.push_back(1e3 * mapper->GetTimeToDraw());
    }
    pair.push_back(ours.PairMs());
    pair_vtk.push_back(ours_vtk.PairMs());
  }
  const double vtk_frame = Median(wall);
  // The last frame is the right eye's: its mean gray against ours shows that VTK drew the same
  // scene.
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->Update();
  vtkImageData* shot = grab->GetOutput();
  const auto* rgb = static_cast<const unsigned char*>(shot->GetScalarPointer());
  const int64_t pixels = int64_t{shot->GetDimensions()[0]} * shot->GetDimensions()[1];
  double vtk_sum = 0;
  for (int64_t i = 0; i < pixels; ++i) vtk_sum += rgb[3 * i];
  const double vtk_mean = vtk_sum / 255.0 / static_cast<double>(pixels);
  const double ms = Median(pair), ms_vtk = Median(pair_vtk);

  std::printf("default scene: %lldx%lldx%lld volume, %lldx%lld per eye, step %.2f, %d threads\n",
              static_cast<long long>(e.nx), static_cast<long long>(e.ny),
              static_cast<long long>(e.nz), static_cast<long long>(rig.width),
              static_cast<long long>(rig.height), step, threads);
  std::printf("medians of %d rounds\n", rounds);
  std::printf(
      "VTK %s vtkFixedPointVolumeRayCastMapper: %.1f ms per frame (ray casting alone "
      "%.1f ms)\n",
      VTK_VERSION, vtk_frame, Median(cast));
  std::printf(
      "stereobs (%s), termination 1e-6: %.1f ms per stereo pair, %.1f M samples per "
      "pair\n",
      render::PacketTarget(), ms, 1e-6 * static_cast<double>(ours.samples));
  std::printf(
      "stereobs (%s), termination 255/32767 as VTK: %.1f ms per stereo pair, %.1f M "
      "samples per pair\n",
      render::PacketTarget(), ms_vtk, 1e-6 * static_cast<double>(ours_vtk.samples));
  std::printf(
      "mean gray of the right eye's frame: VTK %.4f, stereobs %.4f (termination 1e-6), "
      "%.4f (VTK's)\n",
      vtk_mean, ours.right_mean, ours_vtk.right_mean);
  std::printf(
      "stereo pair / one VTK frame: %.2f at termination 1e-6, %.2f at VTK's (target "
      "under 0.25)\n",
      ms / vtk_frame, ms_vtk / vtk_frame);
  return 0;
}
