"""
lifecycle_controller: the controller as a managed node (the ROS 2 node lifecycle).

The same controller as :class:`.controller.Controller`, brought up the way Nav2 brings up
its servers: configure reads and validates the parameters and creates the topics, activate
starts tracking, deactivate sends a zero and goes quiet, cleanup removes the topics,
shutdown does both.
"""

from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn

from .controller import Controller
from .node_main import run
from .parameters import ParameterError


class LifecycleController(Controller, LifecycleNode):
    """
    The controller as a managed node, brought up the way Nav2 brings up its servers.

    - configure: read and validate the parameters (a refused value fails the transition and
      says why), create the subscriptions, publishers and timers;
    - activate: track; the law starts afresh from the measured state;
    - deactivate: one zero command, then quiet (inputs are still heard);
    - cleanup: remove the topics and timers (back to unconfigured);
    - shutdown: a zero if active, then as cleanup.
    """

    def __init__(self, **kwargs):
        LifecycleNode.__init__(self, 'controller', **kwargs)   # configured on configure
        self._declare(check=False)

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Read and validate the parameters; build the controller."""
        try:
            self.configure()
        except ParameterError as error:
            self.get_logger().error(f'configure refused: {error}')
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Start tracking from a fresh law state."""
        self.activate()
        self.get_logger().info('active: tracking')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Send one zero and go quiet."""
        self.deactivate()
        self.get_logger().info('inactive: one zero sent, commanding nothing')
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Remove the topics and timers; the parameters stay."""
        self.cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """Send a zero if active; then remove everything."""
        if self._active:
            self.deactivate()
        self.cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: State) -> TransitionCallbackReturn:
        """Stop commanding and go back to unconfigured."""
        return self.on_shutdown(state)

    def destroy_node(self) -> None:
        """
        Destroy the node together with its lifecycle services.

        rclpy's LifecycleNode leaves its state machine to the garbage collector, and with it
        the lifecycle services and the node on the graph: a managed controller destroyed in
        a script was still found under ``controller/get_state`` and answered nothing.
        """
        self._state_machine.destroy_when_not_in_use()
        super().destroy_node()


def lifecycle_main(args=None) -> int:
    """Run the controller as a managed (lifecycle) node."""
    return run('lifecycle_controller', LifecycleController, args, events=True)


if __name__ == '__main__':
    raise SystemExit(lifecycle_main())
