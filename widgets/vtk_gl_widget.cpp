#include "widgets/vtk_gl_widget.hpp"

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QOpenGLFunctions>
#include <QSurfaceFormat>
#include <QWheelEvent>
#include <vtkCallbackCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

namespace gimballab::widgets {

void VtkGlWidget::setDefaultSurfaceFormat() {
  QSurfaceFormat fmt;
  fmt.setRenderableType(QSurfaceFormat::OpenGL);
  fmt.setVersion(3, 2);
  fmt.setProfile(QSurfaceFormat::CoreProfile);
  fmt.setSwapBehavior(QSurfaceFormat::DoubleBuffer);
  fmt.setRedBufferSize(8);
  fmt.setGreenBufferSize(8);
  fmt.setBlueBufferSize(8);
  fmt.setDepthBufferSize(24);
  fmt.setAlphaBufferSize(8);
  fmt.setStencilBufferSize(0);
  fmt.setSamples(0);  // VTK does its own anti-aliasing
  QSurfaceFormat::setDefaultFormat(fmt);
}

VtkGlWidget::VtkGlWidget(QWidget* parent) : QOpenGLWidget(parent) {
  m_window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  m_window->SetOwnContext(false);
  m_window->SetFrameBlitModeToNoBlit();
  m_window->SetReadyForRendering(false);
  m_window->SetMultiSamples(0);
  m_renderer = vtkSmartPointer<vtkRenderer>::New();
  m_window->AddRenderer(m_renderer);
  m_interactor = vtkSmartPointer<vtkGenericRenderWindowInteractor>::New();
  m_interactor->SetRenderWindow(m_window);
  auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
  m_interactor->SetInteractorStyle(style);
  m_interactor->EnableRenderOff();  // Qt decides when to paint
  m_callback = vtkSmartPointer<vtkCallbackCommand>::New();
  m_callback->SetClientData(this);
  m_callback->SetCallback(&VtkGlWidget::onVtkEvent);
  m_window->AddObserver(vtkCommand::WindowMakeCurrentEvent, m_callback);
  m_window->AddObserver(vtkCommand::WindowIsCurrentEvent, m_callback);
  m_window->AddObserver(vtkCommand::WindowFrameEvent, m_callback);
  m_interactor->AddObserver(vtkCommand::CreateTimerEvent, m_callback);
  m_interactor->AddObserver(vtkCommand::DestroyTimerEvent, m_callback);
  m_timer.setSingleShot(true);
  connect(&m_timer, &QTimer::timeout, this, [this] { m_interactor->TimerEvent(); });
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(false);
  setMinimumSize(200, 200);
}

VtkGlWidget::~VtkGlWidget() {
  makeCurrent();
  m_window->Finalize();
  m_window->RemoveObserver(m_callback);
  doneCurrent();
}

vtkRenderer* VtkGlWidget::renderer() const { return m_renderer; }
vtkGenericOpenGLRenderWindow* VtkGlWidget::renderWindow() const { return m_window; }

void VtkGlWidget::onVtkEvent(vtkObject*, unsigned long event, void* clientData, void* callData) {
  auto* self = static_cast<VtkGlWidget*>(clientData);
  switch (event) {
    case vtkCommand::WindowMakeCurrentEvent:
      // Make the context current, not the widget: the widget's makeCurrent() rebinds Qt's FBO.
      if (QOpenGLContext* ctx = self->context()) ctx->makeCurrent(ctx->surface());
      break;
    case vtkCommand::WindowIsCurrentEvent: {
      bool* isCurrent = static_cast<bool*>(callData);
      *isCurrent = QOpenGLContext::currentContext() == self->context() && self->context() != nullptr;
      break;
    }
    case vtkCommand::WindowFrameEvent:
      self->update();
      break;
    case vtkCommand::CreateTimerEvent:
      self->m_timer.start(10);
      break;
    case vtkCommand::DestroyTimerEvent:
      self->m_timer.stop();
      break;
    default:
      break;
  }
}

void VtkGlWidget::initializeGL() {
  m_window->SetReadyForRendering(true);
  m_window->OpenGLInitContext();
  if (auto* state = m_window->GetState()) {
    state->Reset();
    state->vtkglDepthFunc(GL_LEQUAL);
  }
  m_interactor->Initialize();
}

void VtkGlWidget::resizeGL(int w, int h) {
  const double dpr = devicePixelRatioF();
  const int pw = static_cast<int>(w * dpr), ph = static_cast<int>(h * dpr);
  m_window->SetSize(pw, ph);
  m_interactor->UpdateSize(pw, ph);
}

void VtkGlWidget::paintGL() {
  const double dpr = devicePixelRatioF();
  const int pw = static_cast<int>(width() * dpr), ph = static_cast<int>(height() * dpr);
  m_window->SetSize(pw, ph);
  if (auto* state = m_window->GetState()) state->Reset();
  m_window->Render();
  QOpenGLFunctions* f = context()->functions();
  // Blit VTK's framebuffer into Qt's (never FBO 0: Qt renders the widget into its own FBO).
  auto* extra = context()->extraFunctions();
  extra->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
  f->glDisable(GL_SCISSOR_TEST);
  m_window->BlitDisplayFramebuffer();
  // Force opaque alpha, or grabs come out transparent with Mesa.
  f->glBindFramebuffer(GL_FRAMEBUFFER, defaultFramebufferObject());
  f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  f->glClearColor(0, 0, 0, 1);
  f->glClear(GL_COLOR_BUFFER_BIT);
  f->glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  if (auto* state = m_window->GetState()) state->Reset();
}

void VtkGlWidget::forwardMouse(QMouseEvent* e, unsigned long event) {
  const double dpr = devicePixelRatioF();
  const QPointF p = e->position();
  const int x = static_cast<int>(p.x() * dpr);
  const int y = static_cast<int>((height() - p.y() - 1) * dpr);
  m_interactor->SetEventInformation(x, y, (e->modifiers() & Qt::ControlModifier) ? 1 : 0,
                                    (e->modifiers() & Qt::ShiftModifier) ? 1 : 0);
  m_interactor->InvokeEvent(event, e);
  update();
}

void VtkGlWidget::mousePressEvent(QMouseEvent* e) {
  switch (e->button()) {
    case Qt::LeftButton: forwardMouse(e, vtkCommand::LeftButtonPressEvent); break;
    case Qt::MiddleButton: forwardMouse(e, vtkCommand::MiddleButtonPressEvent); break;
    case Qt::RightButton: forwardMouse(e, vtkCommand::RightButtonPressEvent); break;
    default: break;
  }
}

void VtkGlWidget::mouseReleaseEvent(QMouseEvent* e) {
  switch (e->button()) {
    case Qt::LeftButton: forwardMouse(e, vtkCommand::LeftButtonReleaseEvent); break;
    case Qt::MiddleButton: forwardMouse(e, vtkCommand::MiddleButtonReleaseEvent); break;
    case Qt::RightButton: forwardMouse(e, vtkCommand::RightButtonReleaseEvent); break;
    default: break;
  }
}

void VtkGlWidget::mouseMoveEvent(QMouseEvent* e) { forwardMouse(e, vtkCommand::MouseMoveEvent); }

void VtkGlWidget::wheelEvent(QWheelEvent* e) {
  const double dpr = devicePixelRatioF();
  const QPointF p = e->position();
  m_interactor->SetEventInformation(static_cast<int>(p.x() * dpr), static_cast<int>((height() - p.y() - 1) * dpr));
  m_interactor->InvokeEvent(e->angleDelta().y() > 0 ? vtkCommand::MouseWheelForwardEvent
                                                    : vtkCommand::MouseWheelBackwardEvent, e);
  update();
}

}  // namespace gimballab::widgets
