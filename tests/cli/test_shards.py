"""`--shard K/N` and `emff merge` as a cluster user runs them: N shard runs (a job array), then one merge.

What is asserted comes from outside the sharding code: the outputs of the same command run once, whole, which the
merged outputs must equal byte for byte (for 1, 2 and 3 shards, and with each shard under mpirun -n 2), and the
refusals a user meets when the shards given are not the N shards of one finished run.
"""
import os
import shutil
import subprocess

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
MPI_EXE = os.environ.get("EMFF_MPI_EXE", "")
COMMAND = ["montecarlo", "--samples", "7", "--horizon", "3600", "--no-figures", "--quiet", "--out", "out"]
OUTPUTS = ("montecarlo_reasonable.json", "montecarlo_reasonable.csv")


def emff(cwd, *args, exe=None, prefix=(), env=None):
    return subprocess.run([*prefix, exe or EXE, *map(str, args)], capture_output=True, text=True, timeout=300,
                          cwd=cwd, env=env)


def whole_run(tmp_path):
    """The outputs of the command run once, whole, kept aside; the folder it ran in is emptied."""
    r = emff(tmp_path, *COMMAND)
    assert r.returncode == 0, r.stderr
    reference = {name: (tmp_path / "out" / name).read_bytes() for name in OUTPUTS}
    shutil.rmtree(tmp_path / "out")
    return reference


def shard_journals(tmp_path, count):
    return [str(tmp_path / "out" / f"montecarlo_reasonable.shard-{k}-of-{count}.journal.jsonl")
            for k in range(1, count + 1)]


@pytest.mark.parametrize("count", [1, 2, 3])
def test_merged_shards_are_the_bytes_of_one_run(tmp_path, count):
    reference = whole_run(tmp_path)
    for k in range(1, count + 1):
        r = emff(tmp_path, *COMMAND, "--shard", f"{k}/{count}")
        assert r.returncode == 0, r.stderr
        assert f"shard {k} of {count}" in r.stdout
        # A shard writes its journal and nothing else: the outputs are the merge's.
        assert not (tmp_path / "out" / OUTPUTS[0]).exists()
    r = emff(tmp_path, "merge", *shard_journals(tmp_path, count))
    assert r.returncode == 0, r.stderr
    assert "0 samples computed, 7 resumed" in r.stdout
    for name in OUTPUTS:
        assert (tmp_path / "out" / name).read_bytes() == reference[name], name
    # Merging again (a retry) replaces emff's own merged journal and outputs with the same bytes.
    r = emff(tmp_path, "merge", *shard_journals(tmp_path, count))
    assert r.returncode == 0, r.stderr
    for name in OUTPUTS:
        assert (tmp_path / "out" / name).read_bytes() == reference[name], name


def test_shards_under_mpirun_merge_to_the_bytes_of_one_run(tmp_path):
    if not MPI_EXE:
        pytest.skip("emff-mpi was not built (no MPI found)")
    mpirun = shutil.which("mpirun")
    assert mpirun, "emff-mpi is built but mpirun is missing"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    reference = whole_run(tmp_path)
    for k in (1, 2):
        r = emff(tmp_path, *COMMAND, "--threads", 1, "--shard", f"{k}/2", exe=MPI_EXE, prefix=(mpirun, "-n", "2"),
                 env=env)
        assert r.returncode == 0, r.stdout + r.stderr
    # The recorded command is the shard's (with --threads 1); the merge runs it on one process.
    r = emff(tmp_path, "merge", *shard_journals(tmp_path, 2))
    assert r.returncode == 0, r.stderr
    for name in OUTPUTS:
        assert (tmp_path / "out" / name).read_bytes() == reference[name], name


def test_slurm_job_array_variables_name_the_shard(tmp_path):
    reference = whole_run(tmp_path)
    for task in (5, 6, 7):  # sbatch --array=5-7
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_MIN="5", SLURM_ARRAY_TASK_COUNT="3",
                   SLURM_ARRAY_TASK_STEP="1")
        r = emff(tmp_path, *COMMAND, "--shard", "slurm", env=env)
        assert r.returncode == 0, r.stderr
        assert f"shard {task - 4} of 3" in r.stdout
    r = emff(tmp_path, "merge", *shard_journals(tmp_path, 3))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / OUTPUTS[0]).read_bytes() == reference[OUTPUTS[0]]
    # Outside a job array, and in one with a step, --shard slurm is refused naming the variables.
    env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    r = emff(tmp_path, *COMMAND, "--shard", "slurm", env=env)
    assert r.returncode == 2 and "SLURM_ARRAY_TASK_ID" in r.stderr, r.stderr
    env.update(SLURM_ARRAY_TASK_ID="2", SLURM_ARRAY_TASK_MIN="0", SLURM_ARRAY_TASK_COUNT="3", SLURM_ARRAY_TASK_STEP="2")
    r = emff(tmp_path, *COMMAND, "--shard", "slurm", env=env)
    assert r.returncode == 2 and "step 1" in r.stderr, r.stderr


@pytest.mark.parametrize("shard", ["0/3", "4/3", "3", "a/b", "1/0", "-1/2"])
def test_a_malformed_shard_is_refused(tmp_path, shard):
    r = emff(tmp_path, *COMMAND, "--shard", shard)
    assert r.returncode == 2 and "--shard" in r.stderr, r.stderr


def test_merge_refuses_what_is_not_the_n_shards_of_one_finished_run(tmp_path):
    for k in (1, 2):
        assert emff(tmp_path, *COMMAND, "--shard", f"{k}/2").returncode == 0
    one, two = shard_journals(tmp_path, 2)
    # A shard missing, or given twice.
    r = emff(tmp_path, "merge", one)
    assert r.returncode == 2 and "give all 2 shards" in r.stderr, r.stderr
    r = emff(tmp_path, "merge", one, one)
    assert r.returncode == 2 and "given twice" in r.stderr, r.stderr
    # A shard of another run (another seed).
    other = tmp_path / "other"
    assert emff(tmp_path, *COMMAND[:-1], other, "--seed", 9, "--shard", "2/2").returncode == 0
    r = emff(tmp_path, "merge", one, str(other / "montecarlo_reasonable.shard-2-of-2.journal.jsonl"))
    assert r.returncode == 2 and "another run" in r.stderr and "seed" in r.stderr, r.stderr
    # An unfinished shard (its last record lost): resume it, it says.
    lines = open(two).read().splitlines(keepends=True)
    with open(two, "w") as f:
        f.writelines(lines[:-1])
    r = emff(tmp_path, "merge", one, two)
    assert r.returncode == 2 and "unfinished" in r.stderr and "--resume" in r.stderr, r.stderr
    # A file that is not a journal is never taken for one, and the merged journal never replaces a file emff did not
    # write.
    (tmp_path / "notes.txt").write_text("mine\n")
    r = emff(tmp_path, "merge", str(tmp_path / "notes.txt"))
    assert r.returncode == 2 and "not an emff journal" in r.stderr, r.stderr
    assert emff(tmp_path, *COMMAND, "--shard", "2/2", "--resume").returncode == 0
    mine = tmp_path / "out" / "montecarlo_reasonable.journal.jsonl"
    mine.write_text("my own file\n")
    r = emff(tmp_path, "merge", one, two)
    assert r.returncode == 2 and "not an emff journal" in r.stderr, r.stderr
    assert mine.read_text() == "my own file\n"
    # Journals moved away from the folder their command writes to: the outputs would go elsewhere; refused.
    moved = tmp_path / "moved"
    moved.mkdir()
    mine.unlink()
    for path in (one, two):
        shutil.copy(path, moved)
    r = emff(tmp_path, "merge", *(str(moved / os.path.basename(p)) for p in (one, two)))
    assert r.returncode == 2 and "not in the folder its command writes to" in r.stderr, r.stderr


def test_a_sharded_map_merges_to_the_bytes_of_one_run(tmp_path):
    # The shards are the ensembles' own (roa and sweep run them as montecarlo does): a region-of-attraction map.
    command = ["roa", "--x", "r:-1:1:5", "--horizon", "1800", "--no-figures", "--quiet", "--out", "out"]
    assert emff(tmp_path, *command).returncode == 0
    names = ("roa_reasonable_r.json", "roa_reasonable_r.csv")
    reference = {name: (tmp_path / "out" / name).read_bytes() for name in names}
    shutil.rmtree(tmp_path / "out")
    for k in (1, 2):
        assert emff(tmp_path, *command, "--shard", f"{k}/2").returncode == 0
    r = emff(tmp_path, "merge", *(str(tmp_path / "out" / f"roa_reasonable_r.shard-{k}-of-2.journal.jsonl")
                                  for k in (1, 2)))
    assert r.returncode == 0, r.stderr
    for name in names:
        assert (tmp_path / "out" / name).read_bytes() == reference[name], name
