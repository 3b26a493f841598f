# As falas da naomi em português europeu, por id (a máquina de interação diz ids, nunca texto).
# Um valor é uma fala ou uma lista de variantes (escolhe-se uma ao acaso de cada vez).
# Os {campos} são preenchidos pela máquina: {movement} é o nome falado de um movimento
# ("onda grande"), {n} um número. Cada id e campo aqui tem de existir também em en.yaml.

greet:
  - "Olá! Já te estou a ver. Vamos brincar! Mexe os braços e eu imito-te."
  - "Olá! Agora já te vejo. Mexe os braços e eu faço igual."
calibrate: "Consegues pôr os dois braços no ar, com os cotovelos dobrados, assim? Fica quietinho um bocadinho."
user_lost: "Oh! Para onde foste? Volta para a minha frente para eu te ver."
query_watch:
  - "Mostra-me!"
  - "Está bem, mostra-me! Estou a ver."
recognized:
  - "Eu conheço este! É {movement}! Olha, eu também sei fazer."
  - "Sim! É {movement}! Vê como eu faço."
unknown: "Não conheço este movimento. Ensinas-me? Diz começa quando quiseres."
teach_intro: "Boa, ensina-me um movimento novo! Diz começa quando quiseres, e pára quando acabares."
demo_start:
  - "Estou a ver!"
  - "Vai! Estou a ver-te."
demo_stop:
  - "Obrigado! Esse foi o número {n}. Mostra-me outra vez, ou diz pronto."
  - "Já está, foi o número {n}! Diz começa para mostrares outra vez, ou diz pronto."
demo_too_short: "Foi muito rápido, não consegui ver bem. Vamos tentar outra vez. Diz começa quando quiseres."
learning: "Deixa-me pensar..."
ask_name: "Como vamos chamar a este movimento? Diz: chama-lhe, e depois o nome."
learned: "Aprendi {movement}! Olha, agora já sei fazer."
named: "Está bem! Este movimento chama-se {movement}."
kinesthetic_start: "Os meus braços estão moles. Mexe-os devagarinho para me mostrares o movimento, e diz pára quando acabares."
kinesthetic_stop: "Obrigado! Esse foi o número {n}. Podes mostrar outra vez: diz começa. Ou diz pronto."
show:
  - "Aqui está {movement}!"
  - "Vê-me a fazer {movement}!"
show_unknown: "Hum, ainda não conheço {movement}. Podes ensinar-me!"
cancelled: "Está bem, deixa estar. Vamos continuar a brincar!"
timeout: "Esperei muito tempo, por isso vamos brincar. Mexe os braços e eu imito-te."
estop: "Parei. Não me mexo até dizeres continua."
resumed: "Está bem, já me posso mexer outra vez!"
error: "Ups, alguma coisa correu mal. Vamos tentar outra vez."
nothing_seen: "Não te vi mexer. Vamos tentar outra vez!"
busy: "Espera um bocadinho, ainda estou ocupado."
goodbye_user: "Adeus! Foi muito divertido brincar contigo."
confirm:
  - "É {movement}?"
  - "Hum, acho que conheço. É {movement}?"
confirmed:
  - "Sim, {movement}! Olha, eu também sei fazer."
  - "Bem me parecia! {movement}! Vê como eu faço."
confirm_no: "Ah, então ainda não conheço este. Ensinas-me? Diz começa quando quiseres."
demo_disagrees: "Hum, o número {n} pareceu diferente dos outros, por isso deixei-o de fora. Mostra-me outra vez o mesmo movimento: diz começa."
demo_left_out: "Hum, o número {n} pareceu diferente dos outros, por isso deixei-o de fora. Vou aprender com os outros."
motion_failed: "Ups, agora não consegui fazer {movement}."
robot_missing: "Estou a ver-te, mas ainda não me consigo mexer: o meu corpo não está ligado. Espera por mim, por favor."
robot_lost: "Oh não, não sinto o meu corpo. Espera um bocadinho, já volto."
robot_back: "Voltei! Mexe os braços e eu imito-te."
bad_name: "Não percebi esse nome. Diz: chama-lhe, e depois um nome feito de palavras."
hint_stopped: "Estou parado. Diz continua, e depois pede-me outra vez."
hint_yes_no: "É {movement}? Diz sim ou não, por favor."
hint_no_user: "Ainda não te vejo. Põe-te à minha frente, por favor."
hint_teach_first: "Para me ensinares um movimento, diz: aprende este movimento."
hint_show_first: "Primeiro mostra-me o movimento: diz começa, e pára quando acabares."
hint_recording: "Estou a ver! Diz pára quando acabares."
hint_teaching: "Estamos a aprender um movimento novo. Diz começa, pára ou pronto, ou diz cancela."
hint_name: "Eu peço-te um nome quando me ensinares um movimento novo."
# o jogo do imita-me
game_intro: "Vamos jogar ao imita-me! Eu mostro um movimento e tu fazes igualzinho a mim."
game_watch:
  - "Olha para mim! Isto é {movement}."
  - "Presta atenção: {movement}!"
game_your_turn:
  - "Agora tu! Imita-me!"
  - "É a tua vez! Faz como eu!"
game_great:
  - "Uau! Igualzinho a mim! És uma estrela!"
  - "Perfeito! Foi mesmo como eu!"
game_good:
  - "Muito bem! Estiveste quase!"
  - "Boa! Quase igual a mim!"
game_try:
  - "Boa tentativa! Vamos fazer outro!"
  - "Muito bem por tentares! Vamos continuar!"
game_not_seen: "Não te consegui ver a imitar esse. Vamos ao próximo!"
game_over: "Foi tão divertido! Jogámos {n} movimentos. Muito bem!"
game_stopped: "Está bem, paramos o jogo. Vamos continuar a brincar!"
game_unavailable: "Ainda não sei nenhum movimento para jogar ao imita-me. Ensina-me um!"
hint_game: "Estamos a jogar ao imita-me! Olha para mim e imita-me, ou diz: parar o jogo."
hint_playing: "Já estamos a jogar ao imita-me!"
hint_no_game: "Agora não estamos a jogar ao imita-me. Diz: vamos jogar."
