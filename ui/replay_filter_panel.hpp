#pragma once
/// \file replay_filter_panel.hpp
/// The filters the replay workspace compares: the registry's list (batch-only smoothers
/// first) with a check box and a colour each, and the parameters of the filter selected in the
/// list as spin boxes with their units and sliders. Any change is announced (debounced by the
/// workspace) with the choices as core takes them.
#include <QColor>
#include <QWidget>
#include <map>
#include <string>
#include <vector>

#include "core/evaluation/replay_model.hpp"

class QListWidget;
class QFormLayout;
class QGroupBox;
class QLabel;

namespace gimballab::ui {

class ReplayFilterPanel : public QWidget {
  Q_OBJECT
 public:
  explicit ReplayFilterPanel(QWidget* parent = nullptr);
  /// Checked filters with their parameters, in the list's order.
  std::vector<core::replay::FilterChoice> choices() const;
  /// Checks exactly these filters and sets their parameters (others keep theirs).
  void setChoices(const std::vector<core::replay::FilterChoice>& choices);
  /// Sets one parameter of a filter (shown when that filter is selected).
  void setParam(const std::string& filter, const std::string& param, double value);
  /// The colour of a filter (the same in every plot and the 3D view).
  static QColor colour(const std::string& filter);
  QListWidget* list() const { return m_list; }

 signals:
  void changed();

 private:
  void showParams(const std::string& filter);
  QListWidget* m_list;
  QGroupBox* m_paramBox;
  QFormLayout* m_form;
  QLabel* m_description;
  std::map<std::string, std::map<std::string, double>> m_params;
  std::string m_shown;
  bool m_updating = false;
};

}  // namespace gimballab::ui
