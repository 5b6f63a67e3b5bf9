#include "widgets/vtk_gl_widget.hpp"

#include <QMouseEvent>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QOpenGLFramebufferObject>
#include <QOpenGLFunctions>
#include <QPainter>
#include <QSurfaceFormat>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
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

VtkGlWidget::VtkGlWidget(QWidget* parent) : QWidget(parent) {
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
  // The picture covers the whole widget: nothing below it needs painting first.
  setAttribute(Qt::WA_OpaquePaintEvent);
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(false);
  setMinimumSize(200, 200);
}

VtkGlWidget::~VtkGlWidget() {
  if (m_context && m_context->makeCurrent(m_surface.get())) {
    m_fbo.reset();
    m_window->Finalize();
    m_context->doneCurrent();
  }
  m_window->RemoveObserver(m_callback);
  m_interactor->RemoveObserver(m_callback);
}

vtkRenderer* VtkGlWidget::renderer() const { return m_renderer; }
vtkGenericOpenGLRenderWindow* VtkGlWidget::renderWindow() const { return m_window; }

void VtkGlWidget::onVtkEvent(vtkObject*, unsigned long event, void* clientData, void* callData) {
  auto* self = static_cast<VtkGlWidget*>(clientData);
  switch (event) {
    case vtkCommand::WindowMakeCurrentEvent:
      if (self->m_context) self->m_context->makeCurrent(self->m_surface.get());
      break;
    case vtkCommand::WindowIsCurrentEvent: {
      bool* isCurrent = static_cast<bool*>(callData);
      *isCurrent = self->m_context && QOpenGLContext::currentContext() == self->m_context.get();
      break;
    }
    case vtkCommand::WindowFrameEvent:
      // VTK finished a frame: ours are finished in renderFrame (asking for another paint
      // there would render again and again).
      if (!self->m_rendering) self->update();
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

bool VtkGlWidget::ensureContext() {
  if (m_context) return true;
  if (m_contextFailed) return false;
  auto surface = std::make_unique<QOffscreenSurface>();
  surface->setFormat(QSurfaceFormat::defaultFormat());
  surface->create();
  auto context = std::make_unique<QOpenGLContext>();
  context->setFormat(QSurfaceFormat::defaultFormat());
  if (!surface->isValid() || !context->create() || !context->makeCurrent(surface.get())) {
    m_contextFailed = true;
    return false;
  }
  m_surface = std::move(surface);
  m_context = std::move(context);
  m_window->SetReadyForRendering(true);
  m_window->OpenGLInitContext();
  if (auto* state = m_window->GetState()) {
    state->Reset();
    state->vtkglDepthFunc(GL_LEQUAL);
  }
  m_interactor->Initialize();
  return true;
}

bool VtkGlWidget::renderFrame() {
  if (!ensureContext()) return false;
  if (!m_context->makeCurrent(m_surface.get())) return false;
  const double dpr = devicePixelRatioF();
  const QSize px(std::max(1, static_cast<int>(std::lround(width() * dpr))),
                 std::max(1, static_cast<int>(std::lround(height() * dpr))));
  if (!m_fbo || m_fbo->size() != px) {
    m_fbo.reset();
    m_fbo = std::make_unique<QOpenGLFramebufferObject>(px);
  }
  const int* size = m_window->GetSize();
  if (size[0] != px.width() || size[1] != px.height()) {
    m_window->SetSize(px.width(), px.height());
    m_interactor->UpdateSize(px.width(), px.height());
  }
  m_rendering = true;
  if (auto* state = m_window->GetState()) state->Reset();
  m_window->Render();
  QOpenGLFunctions* f = m_context->functions();
  // VTK renders into framebuffers of its own: copy its picture into ours.
  m_context->extraFunctions()->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, m_fbo->handle());
  f->glDisable(GL_SCISSOR_TEST);
  m_window->BlitDisplayFramebuffer();
  // Opaque alpha, or the picture comes out transparent with Mesa.
  f->glBindFramebuffer(GL_FRAMEBUFFER, m_fbo->handle());
  f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  f->glClearColor(0, 0, 0, 1);
  f->glClear(GL_COLOR_BUFFER_BIT);
  f->glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  m_image = m_fbo->toImage(true);
  f->glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (auto* state = m_window->GetState()) state->Reset();
  m_rendering = false;
  m_image.setDevicePixelRatio(dpr);
  ++m_frames;
  return true;
}

QImage VtkGlWidget::grabFramebuffer() {
  if (!renderFrame()) return {};
  QImage out = m_image;
  out.setDevicePixelRatio(1.0);
  return out;
}

void VtkGlWidget::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  if (!renderFrame()) {
    painter.fillRect(rect(), palette().window());
    painter.setPen(palette().color(QPalette::WindowText));
    painter.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap, tr("The 3D view needs OpenGL."));
    return;
  }
  painter.drawImage(QPointF(0, 0), m_image);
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
