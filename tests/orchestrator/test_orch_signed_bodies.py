"""One signing definition: the body an agent core signs (core.messages) is the body the
orchestrator recomputes from the ROS message that carries it, so the runner's envelopes and
the nodes' messages verify alike."""
import pytest

from uav_crowd_msgs.msg import UavStatus

from edge_orchestrator import conversions as conv
from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.messages import (STATE_IDLE, STATE_STOPPED, Participant, outcome_body,
                                             status_body)


def test_state_codes_are_the_message_constants():
    assert (STATE_IDLE, STATE_STOPPED) == (UavStatus.STATE_IDLE, UavStatus.STATE_STOPPED)


@pytest.mark.parametrize("available,task_id", [(True, None), (True, "task3"), (False, None)])
def test_a_status_survives_the_message_unchanged(available, task_id):
    part = Participant(CredentialAuthority(make_throwaway_secret()).issue("uav_2", 0.0))
    body = status_body(uav_id="uav_2", episode=4, tick=17, cell=(3, 9), energy=0.625, payload=1.5,
                       available=available, task_id=task_id)
    env = part.sign(body)
    msg = conv.status_msg(env, body, rep=0.7, stamp=UavStatus().stamp)
    assert conv.status_body(msg) == body
    assert conv.status_envelope(msg) == env


def test_an_outcome_survives_the_message_unchanged():
    part = Participant(CredentialAuthority(make_throwaway_secret()).issue("uav_0", 0.0))
    body = outcome_body(uav_id="uav_0", episode=1, tick=30, task_id="task0", success=False,
                        collision=True, dropout=False, steps=12, energy_used=0.25, distance=11.5)
    env = part.sign(body)
    msg = conv.outcome_msg(env, body, stamp=UavStatus().stamp)
    assert conv.outcome_body(msg) == body
    assert conv.outcome_envelope(msg) == env
