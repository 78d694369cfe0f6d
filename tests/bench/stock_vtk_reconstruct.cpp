// The reconstruction a VTK user would write instead of ivorybill, for the benchmark's side-by-side:
// reader -> vtkFlyingEdges3D -> vtkPolyDataConnectivityFilter (largest region) ->
// vtkWindowedSincPolyDataFilter -> vtkQuadricDecimation (to 10%) -> vtkXMLPolyDataWriter, for skin
// and for bone. Prints one JSON object: per-step seconds, triangle counts, wall time and peak RSS.
//
//   stock_vtk_reconstruct CT.nrrd SKIN_HU BONE_HU OUT_DIR
#include <vtkFlyingEdges3D.h>
#include <vtkNew.h>
#include <vtkNrrdReader.h>
#include <vtkPolyData.h>
#include <vtkPolyDataConnectivityFilter.h>
#include <vtkQuadricDecimation.h>
#include <vtkWindowedSincPolyDataFilter.h>
#include <vtkXMLPolyDataWriter.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

long peak_rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

std::string surface(vtkAlgorithmOutput* image, double isovalue, const std::string& file) {
  double t = now();
  vtkNew<vtkFlyingEdges3D> iso;
  iso->SetInputConnection(image);
  iso->SetValue(0, isovalue);
  iso->ComputeNormalsOff();
  iso->Update();
  const double t_iso = now() - t;
  const long iso_triangles = iso->GetOutput()->GetNumberOfPolys();

  t = now();
  vtkNew<vtkPolyDataConnectivityFilter> largest;
  largest->SetInputConnection(iso->GetOutputPort());
  largest->SetExtractionModeToLargestRegion();
  largest->Update();
  const double t_conn = now() - t;

  t = now();
  vtkNew<vtkWindowedSincPolyDataFilter> smooth;
  smooth->SetInputConnection(largest->GetOutputPort());
  smooth->SetNumberOfIterations(20);
  smooth->SetPassBand(0.1);
  smooth->NormalizeCoordinatesOn();
  smooth->Update();
  const double t_smooth = now() - t;

  t = now();
  vtkNew<vtkQuadricDecimation> decimate;
  decimate->SetInputConnection(smooth->GetOutputPort());
  decimate->SetTargetReduction(0.9);
  decimate->Update();
  const double t_dec = now() - t;

  t = now();
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputConnection(decimate->GetOutputPort());
  writer->SetFileName(file.c_str());
  writer->SetDataModeToBinary();
  writer->Write();
  const double t_write = now() - t;

  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"isovalue_hu\": %g, \"isosurface_triangles\": %ld, \"triangles\": %lld, \"flying_edges_s\": %.3f, "
                "\"connectivity_s\": %.3f, \"windowed_sinc_s\": %.3f, \"quadric_decimation_s\": %.3f, \"write_s\": %.3f}",
                isovalue, iso_triangles, static_cast<long long>(decimate->GetOutput()->GetNumberOfPolys()), t_iso,
                t_conn, t_smooth, t_dec, t_write);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s CT.nrrd SKIN_HU BONE_HU OUT_DIR\n", argv[0]);
    return 2;
  }
  const double t0 = now();
  vtkNew<vtkNrrdReader> reader;
  reader->SetFileName(argv[1]);
  reader->Update();
  const double t_read = now() - t0;
  const std::string out = argv[4];
  std::string skin = surface(reader->GetOutputPort(), std::stod(argv[2]), out + "/skin.vtp");
  std::string bone = surface(reader->GetOutputPort(), std::stod(argv[3]), out + "/skeleton.vtp");
  std::printf("{\"read_s\": %.3f, \"skin\": %s, \"skeleton\": %s, \"wall_s\": %.3f, \"peak_rss_bytes\": %ld}\n", t_read,
              skin.c_str(), bone.c_str(), now() - t0, peak_rss_kib() * 1024);
  return 0;
}
