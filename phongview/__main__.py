from phongview.cli.main import run

run()
