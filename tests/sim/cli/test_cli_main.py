"""The `picksim` entry point: the subcommand table agrees with the modules, and listing or
mistyping a subcommand imports none of them (`main.SUBCOMMANDS`)."""

import argparse
import subprocess
import sys
from importlib import import_module

from picksim.sim.cli.main import SUBCOMMANDS, build_parser


def test_the_subcommand_table_names_what_each_module_registers_with_its_help():
    for module in sorted({m for m, _ in SUBCOMMANDS.values()}):
        sub = argparse.ArgumentParser().add_subparsers()
        import_module(f"picksim.sim.cli.{module}").register(sub)
        registered = {a.dest: a.help for a in sub._choices_actions}
        listed = {name: text for name, (m, text) in SUBCOMMANDS.items() if m == module}
        assert registered == listed, module


def test_a_named_subcommand_gets_its_real_parser_and_every_other_is_listed():
    parser = build_parser(["hold", "--duration", "1"])
    assert parser.parse_args(["hold", "--duration", "1"]).duration == 1.0
    full = build_parser()
    names = [a.dest for a in full._subparsers._group_actions[0]._choices_actions]
    assert names == list(SUBCOMMANDS)


def test_help_and_a_mistyped_subcommand_answer_without_importing_the_simulator():
    probe = (
        "import sys\n"
        "from picksim.sim.cli.main import main\n"
        "for argv in (['--help'], ['evl']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit as exc:\n"
        "        print('exit', exc.code)\n"
        "heavy = [m for m in ('mujoco', 'pinocchio', 'numba', 'rerun') if m in sys.modules]\n"
        "print('heavy', heavy, [m for m in sys.modules if m.startswith('picksim.sim.cli.cli_')])\n"
    )
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "exit 0" in run.stdout and "exit 2" in run.stdout
    assert "heavy [] []" in run.stdout, run.stdout
    errors = [line for line in run.stderr.splitlines() if line]
    assert len(errors) == 1 and "invalid choice: 'evl'" in errors[0], run.stderr


def test_a_bad_flag_of_run_or_eval_answers_without_importing_the_simulator():
    """The episode machinery (MuJoCo, Pinocchio, numba's kernels, Rerun: 3-5 s of imports)
    loads once the arguments are read: a mistyped flag is one line and exit code 2 at once."""
    probe = (
        "import sys\n"
        "from picksim.sim.cli.main import main\n"
        "argv = sys.argv[1:]\n"
        "try:\n"
        "    main(argv)\n"
        "except SystemExit as exc:\n"
        "    print('exit', exc.code)\n"
        "heavy = [m for m in ('mujoco', 'pinocchio', 'numba', 'rerun') if m in sys.modules]\n"
        "print('heavy', heavy)\n"
    )
    for argv, why in (
        (
            ["eval", "--scene", "orchard", "--seeds", "0:1", "--out", "o", "--bogus"],
            "unrecognized arguments: --bogus",
        ),
        (["run", "--seed", "x"], "argument --seed: invalid int value: 'x'"),
        (["run", "--order", "fastest"], "argument --order: invalid choice: 'fastest'"),
        (
            ["eval", "--scene", "orchard", "--out", "o", "--record", "some"],
            "argument --record: invalid choice: 'some'",
        ),
    ):
        run = subprocess.run(
            [sys.executable, "-c", probe, *argv], capture_output=True, text=True, timeout=60
        )  # fmt: skip
        assert run.returncode == 0, run.stderr
        assert "exit 2" in run.stdout and "heavy []" in run.stdout, (argv, run.stdout)
        errors = [line for line in run.stderr.splitlines() if line]
        assert len(errors) == 1 and why in errors[0], (argv, run.stderr)
