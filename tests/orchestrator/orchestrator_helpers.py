"""Shared builder for the orchestrator core tests (not a test module)."""
from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.registry import UavProfile


def build(n_uavs=3, mode="crowd", ledger_path=None, seed=0, **cfg):
    orch = Orchestrator(OrchestratorConfig(mode=mode, ledger_path=ledger_path, **cfg),
                        make_throwaway_secret(), seed)
    parts = {}
    for k in range(n_uavs):
        uid = f"uav{k}"
        cred = orch.issue_credential(uid, 0.0)
        orch.register(uid, UavProfile(rep_prior=0.8), cred.token, 0.0)
        parts[uid] = Participant(cred)
        orch.report_status(parts[uid].status((k, 0), 1.0, 0.0), 0.0)
    return orch, parts
