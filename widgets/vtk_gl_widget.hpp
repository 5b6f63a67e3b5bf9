#pragma once
/// \file vtk_gl_widget.hpp
/// A widget showing a vtkGenericOpenGLRenderWindow (Debian's VTK Qt module is built for Qt 5,
/// so Qt 6 programs host VTK themselves; see the notes on Qt 6 and VTK 9.1).
///
/// VTK renders into a framebuffer of an OpenGL context of the widget's own (on an offscreen
/// surface); the picture is read back and painted like any other widget. The window holding
/// the view therefore stays a plain raster window: a QOpenGLWidget would make Qt compose the
/// whole top-level window through OpenGL at every repaint of any of its widgets, which on a
/// software renderer (Mesa's llvmpipe) costs more than everything else the live views draw.
/// QWidget::grab() and screenshots include the 3D view as they are.
#include <QImage>
#include <QTimer>
#include <QWidget>
#include <cstddef>
#include <memory>
#include <vtkSmartPointer.h>

class QOffscreenSurface;
class QOpenGLContext;
class QOpenGLFramebufferObject;
class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkCallbackCommand;
class vtkObject;

namespace gimballab::widgets {

/// Renders a VTK scene and forwards mouse input to a VTK interactor (trackball camera: left
/// drag orbits, wheel zooms, middle drag pans). The scene is rendered when the widget paints:
/// after render() / update(), a resize or an expose, never because another widget repainted.
class VtkGlWidget : public QWidget {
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
  /// Renders the scene now at the widget's size (times its device pixel ratio) and returns
  /// the picture (null when no OpenGL context could be made).
  QImage grabFramebuffer();
  /// Frames rendered so far (for tests and the benchmarks).
  std::size_t framesRendered() const { return m_frames; }

 protected:
  void paintEvent(QPaintEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;

 private:
  static void onVtkEvent(vtkObject* caller, unsigned long event, void* clientData, void* callData);
  void forwardMouse(QMouseEvent* e, unsigned long event);
  /// Makes the context, its surface and VTK's OpenGL state (once); false when OpenGL is not
  /// available (e.g. the offscreen platform).
  bool ensureContext();
  /// Renders into m_image; false without OpenGL.
  bool renderFrame();

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> m_window;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> m_interactor;
  vtkSmartPointer<vtkRenderer> m_renderer;
  vtkSmartPointer<vtkCallbackCommand> m_callback;
  std::unique_ptr<QOffscreenSurface> m_surface;
  std::unique_ptr<QOpenGLContext> m_context;
  std::unique_ptr<QOpenGLFramebufferObject> m_fbo;
  QImage m_image;
  QTimer m_timer;
  bool m_contextFailed = false;
  bool m_rendering = false;
  std::size_t m_frames = 0;
};

}  // namespace gimballab::widgets
