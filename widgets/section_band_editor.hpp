#pragma once
/// \file section_band_editor.hpp
/// Editable time bands on a TimeSeriesPlot: the user drags a band's left or right edge with the
/// mouse (the cursor turns into a horizontal resize arrow near an edge), clicks inside a band
/// to select it, and the selected band is drawn with a bold outline. The editor only reports
/// what the user did (edgeMoving while dragging, edgeMoved on release, bandClicked); the owner
/// decides what the bands mean, snaps the times and calls setBandRange().
#include <QColor>
#include <QObject>
#include <QString>
#include <vector>

class QMouseEvent;
class QCPItemRect;

namespace gimballab::widgets {

class TimeSeriesPlot;

/// One band as the editor shows it.
struct EditableBand {
  double t0_s = 0.0;  ///< left edge, s
  double t1_s = 0.0;  ///< right edge, s
  QString label;      ///< text drawn at the top of the band
  QColor color;       ///< fill (translucent) and edge colour
};

class SectionBandEditor : public QObject {
  Q_OBJECT
 public:
  /// Edits bands on `plot` (the editor owns every band of that plot: setBands() clears the rest).
  explicit SectionBandEditor(TimeSeriesPlot* plot, QObject* parent = nullptr);

  /// Replaces all bands (index = position in `bands`).
  void setBands(const std::vector<EditableBand>& bands);
  /// Moves the edges of band `index` (no signal).
  void setBandRange(int index, double t0_s, double t1_s);
  /// Band `index` with a bold outline, -1 for none.
  void setSelected(int index);
  int selected() const { return m_selected; }
  int bandCount() const { return static_cast<int>(m_bands.size()); }
  /// The band as currently shown (index must be valid).
  const EditableBand& band(int index) const { return m_bands[static_cast<std::size_t>(index)]; }
  /// Enables or disables editing with the mouse (selection by click stays on). Default on.
  void setEditable(bool editable) { m_editable = editable; }
  /// Distance from an edge within which a press grabs it, px. Default 6.
  void setGrabTolerancePx(double px) { m_tolerance_px = px; }
  /// Pixel x of time t on the plot (for tests and tool tips).
  double timeToPixel(double t_s) const;
  TimeSeriesPlot* plot() const { return m_plot; }

 signals:
  /// While dragging: the band's edges as the mouse puts them (not snapped).
  void edgeMoving(int index, double t0_s, double t1_s);
  /// Drag finished: edges before and after.
  void edgeMoved(int index, double old_t0_s, double old_t1_s, double t0_s, double t1_s);
  /// A click inside band `index` that did not grab an edge.
  void bandClicked(int index);

 private:
  struct Grab {
    int index = -1;
    bool left = true;
    double old_t0 = 0.0, old_t1 = 0.0;
  };
  Grab edgeAt(double x_px) const;
  void press(QMouseEvent* e);
  void move(QMouseEvent* e);
  void release(QMouseEvent* e);
  void updateHighlight();

  TimeSeriesPlot* m_plot;
  std::vector<EditableBand> m_bands;
  QCPItemRect* m_highlight = nullptr;
  Grab m_drag;
  int m_selected = -1;
  bool m_editable = true;
  bool m_restoreRangeDrag = false;
  double m_tolerance_px = 6.0;
};

}  // namespace gimballab::widgets
