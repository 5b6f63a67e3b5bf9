#pragma once
/// \file vtk_gl_widget.hpp
/// A QOpenGLWidget hosting a vtkGenericOpenGLRenderWindow (Debian's VTK Qt module is built for
/// Qt 5, so Qt 6 programs host VTK themselves; see the notes on Qt 6 and VTK 9.1).
#include <QOpenGLWidget>
#include <QTimer>
#include <vtkNew.h>
#include <vtkSmartPointer.h>

class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkCallbackCommand;
class vtkObject;

namespace gimballab::widgets {

/// Renders a VTK scene into Qt's framebuffer and forwards mouse input to a VTK interactor
/// (trackball camera: left drag orbits, wheel zooms, middle drag pans).
class VtkGlWidget : public QOpenGLWidget {
  Q_OBJECT
 public:
  explicit VtkGlWidget(QWidget* parent = nullptr);
  ~VtkGlWidget() override;
  /// Sets the default surface format VTK needs (OpenGL 3.2 core, depth buffer). Call before
  /// the QApplication is created.
  static void setDefaultSurfaceFormat();
  vtkRenderer* renderer() const;
  vtkGenericOpenGLRenderWindow* renderWindow() const;
  /// Request a redraw.
  void render() { update(); }

 protected:
  void initializeGL() override;
  void paintGL() override;
  void resizeGL(int w, int h) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;

 private:
  static void onVtkEvent(vtkObject* caller, unsigned long event, void* clientData, void* callData);
  void forwardMouse(QMouseEvent* e, unsigned long event);

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> m_window;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> m_interactor;
  vtkSmartPointer<vtkRenderer> m_renderer;
  vtkSmartPointer<vtkCallbackCommand> m_callback;
  QTimer m_timer;
};

}  // namespace gimballab::widgets
